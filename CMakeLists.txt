cmake_minimum_required(VERSION 3.20)
project(hord VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# -O3, as CGAL builds its Release examples: against -O2 the same meshes in
# 4-5 % less CPU time on aal (-march=native and LTO gave nothing more).
set(CMAKE_CXX_FLAGS_RELEASE "-O3")

option(HORD_BUILD_TESTS "Build the test suite" ON)
option(HORD_BUILD_BENCH "Build benchmarks" ON)
option(HORD_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
# The Python module (python/) is built when pybind11 (Debian pybind11-dev) is
# found, for Debian's /usr/bin/python3 unless Python_EXECUTABLE says otherwise.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python QUIET COMPONENTS Interpreter Development.Module)
if(Python_FOUND)
  find_package(pybind11 CONFIG QUIET)
endif()
set(HORD_PYTHON_DEFAULT ${pybind11_FOUND})
if(HORD_SANITIZE)
  set(HORD_PYTHON_DEFAULT OFF)  # an ASan module does not load into a plain python3
endif()
option(HORD_BUILD_PYTHON "Build the Python module hord (pybind11)" ${HORD_PYTHON_DEFAULT})
option(HORD_FUZZ "Build the libFuzzer harnesses of tests/fuzz (clang; instruments the whole build)" OFF)

if(HORD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(HORD_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "HORD_FUZZ needs clang (CC=clang CXX=clang++), see scripts/fuzz.sh")
  endif()
  # -O1 as OSS-Fuzz builds: compiles much faster than -O2 under the sanitizers.
  set(CMAKE_CXX_FLAGS_RELEASE "-O1")
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer -gline-tables-only)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(TBB REQUIRED)
find_package(fmt REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(ZLIB REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)  # .xdmf output (libhdf5-dev)
find_package(ITK REQUIRED COMPONENTS ITKIOImageBase ITKIONIFTI ITKIONRRD ITKIOMeta ITKIOPNG ITKIOTIFF)

set(HORD_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  # GCC 12 at -O3 warns inside libstdc++'s std::string and fmt's buffer code
  # inlined into ours (prechecks.cpp, the CLI), for sizes no path can reach:
  # false positives of GCC 12, in headers that are not ours.
  list(APPEND HORD_WARNINGS -Wno-restrict -Wno-stringop-overflow)
endif()

# Every stage lives in its own folder under src/; the library is all of them.
file(GLOB_RECURSE HORD_SOURCES CONFIGURE_DEPENDS src/*.cpp)
list(FILTER HORD_SOURCES EXCLUDE REGEX "src/io/itk_.*\\.cpp$")
file(GLOB HORD_ITK_SOURCES CONFIGURE_DEPENDS src/io/itk_*.cpp)

# ITK is confined to one small object library so its headers and factory
# registration do not leak into the rest of the build.
add_library(hord_itk OBJECT ${HORD_ITK_SOURCES})
target_include_directories(hord_itk PRIVATE include src ${ITK_INCLUDE_DIRS})
target_compile_definitions(hord_itk PRIVATE ITK_IO_FACTORY_REGISTER_MANAGER)
include(${ITK_USE_FILE})
target_link_libraries(hord_itk PRIVATE ${ITK_LIBRARIES} fmt::fmt)
if(HORD_FUZZ)
  include(cmake/itk_clang_shim.cmake)
  hord_itk_clang_shim(HORD_ITK_CLANG_SHIM)
  target_compile_options(hord_itk PRIVATE -include ${HORD_ITK_CLANG_SHIM})
endif()
set_target_properties(hord_itk PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(HORD_FUZZ)
  # The parsers' part of the library on its own, so that their harnesses
  # (tests/fuzz) link and start fuzzing before the rest is built.
  set(HORD_IO_SOURCES ${HORD_SOURCES})
  list(FILTER HORD_IO_SOURCES INCLUDE REGEX "/src/(io|image|mesh|util)/")
  list(FILTER HORD_SOURCES EXCLUDE REGEX "/src/(io|image|mesh|util)/")
  add_library(hord_io STATIC ${HORD_IO_SOURCES} $<TARGET_OBJECTS:hord_itk>)
  target_include_directories(hord_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_compile_options(hord_io PRIVATE ${HORD_WARNINGS})
  target_link_libraries(hord_io PUBLIC TBB::tbb fmt::fmt nlohmann_json::nlohmann_json ${ITK_LIBRARIES} ZLIB::ZLIB
                        HDF5::HDF5)  # src/io/xdmf_write.cpp
  add_library(hord STATIC ${HORD_SOURCES})
  target_link_libraries(hord PUBLIC hord_io)
else()
  add_library(hord STATIC ${HORD_SOURCES} $<TARGET_OBJECTS:hord_itk>)
endif()
target_include_directories(hord PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
                                PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_options(hord PRIVATE ${HORD_WARNINGS})
target_link_libraries(hord PUBLIC TBB::tbb fmt::fmt nlohmann_json::nlohmann_json
                           PRIVATE ${ITK_LIBRARIES} ZLIB::ZLIB HDF5::HDF5)
# Position-independent so that the Python module (a shared object) can link it.
set_target_properties(hord PROPERTIES POSITION_INDEPENDENT_CODE ON)

file(GLOB HORD_APP_SOURCES CONFIGURE_DEPENDS apps/*.cpp)
add_executable(hord_cli ${HORD_APP_SOURCES})
set_target_properties(hord_cli PROPERTIES OUTPUT_NAME hord RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
target_include_directories(hord_cli PRIVATE src)
target_compile_options(hord_cli PRIVATE ${HORD_WARNINGS})
target_link_libraries(hord_cli PRIVATE hord CLI11::CLI11)

if(HORD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(HORD_BUILD_TESTS OR HORD_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(HORD_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(HORD_BUILD_PYTHON)
  add_subdirectory(python)
endif()
