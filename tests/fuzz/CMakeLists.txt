# Fuzz harnesses (fuzz_*.cpp, one per parser or property) and their replay.
#
# -DHORD_FUZZ=ON (clang only, e.g. build-fuzz/, see scripts/fuzz.sh): the whole
# build is instrumented (top-level CMakeLists.txt) and each harness becomes a
# libFuzzer binary build-fuzz/fuzz/fuzz_<name>.
#
# With the tests (every build): replay_<name> runs the harness over its stored
# corpus (corpus/<name>/) and regression inputs (regressions/<name>/) under
# ASan+UBSan, as the CTest test fuzz_replay_<name>. In a plain build the
# sanitized code is a second copy of the library, hord_asan (-O1); in a
# sanitized or fuzz build the library itself already is.
file(GLOB HORD_FUZZ_HARNESSES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
set(HORD_SAN_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)

if(HORD_FUZZ)
  foreach(src ${HORD_FUZZ_HARNESSES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src)
    if(name MATCHES "^fuzz_(inr|image|vtu|msh|medit)$")
      target_link_libraries(${name} PRIVATE hord_io)  # parsers only (builds first)
    else()
      target_link_libraries(${name} PRIVATE hord)
    endif()
    target_link_libraries(${name} PRIVATE ${ITK_LIBRARIES})
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    target_compile_options(${name} PRIVATE -include ${HORD_ITK_CLANG_SHIM})
    set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  endforeach()
  # Seed inputs from files the project writes (scripts/fuzz.sh --seed).
  # make_fuzz_seeds_images: the image seeds alone, from the parsers' part.
  add_executable(make_fuzz_seeds make_seeds.cpp)
  target_link_libraries(make_fuzz_seeds PRIVATE hord)
  add_executable(make_fuzz_seeds_images make_seeds.cpp)
  target_compile_definitions(make_fuzz_seeds_images PRIVATE HORD_SEEDS_IMAGES_ONLY)
  target_link_libraries(make_fuzz_seeds_images PRIVATE hord_io)
  foreach(t make_fuzz_seeds make_fuzz_seeds_images)
    target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/src)
    set_target_properties(${t} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  endforeach()
endif()

if(NOT HORD_BUILD_TESTS)
  return()
endif()

option(HORD_REPLAY_SANITIZED "Replay the fuzz inputs under ASan+UBSan (builds hord_asan in a plain build)" ON)
if(HORD_FUZZ OR HORD_SANITIZE OR NOT HORD_REPLAY_SANITIZED)
  set(HORD_REPLAY_LIB hord)
else()
  add_library(hord_asan STATIC ${HORD_SOURCES} ${HORD_ITK_SOURCES})
  target_include_directories(hord_asan PUBLIC ${PROJECT_SOURCE_DIR}/include PRIVATE ${PROJECT_SOURCE_DIR}/src
                                       ${ITK_INCLUDE_DIRS})
  target_compile_definitions(hord_asan PRIVATE ITK_IO_FACTORY_REGISTER_MANAGER)
  target_compile_options(hord_asan PUBLIC ${HORD_SAN_FLAGS} PRIVATE -O1)
  target_link_options(hord_asan PUBLIC -fsanitize=address,undefined)
  target_link_libraries(hord_asan PUBLIC TBB::tbb fmt::fmt nlohmann_json::nlohmann_json ${ITK_LIBRARIES}
                        ZLIB::ZLIB HDF5::HDF5)
  set(HORD_REPLAY_LIB hord_asan)
endif()

foreach(src ${HORD_FUZZ_HARNESSES})
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "^fuzz_" "" short ${name})
  add_executable(replay_${short} ${src} replay_main.cpp)
  target_include_directories(replay_${short} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(replay_${short} PRIVATE ${HORD_REPLAY_LIB} ${ITK_LIBRARIES})
  target_compile_options(replay_${short} PRIVATE -O1)
  if(HORD_FUZZ)
    target_compile_options(replay_${short} PRIVATE -include ${HORD_ITK_CLANG_SHIM})
  endif()
  set(inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${short})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${short})
    list(APPEND inputs ${CMAKE_CURRENT_SOURCE_DIR}/regressions/${short})
  endif()
  add_test(NAME fuzz_replay_${short} COMMAND replay_${short} ${inputs})
  # max_allocation_size_mb: as the fuzzers' -malloc_limit_mb, a single
  # allocation over 1 GB for an input of at most 32 kB is a finding.
  set_tests_properties(fuzz_replay_${short} PROPERTIES LABELS fuzz ENVIRONMENT
    "ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:max_allocation_size_mb=1024;UBSAN_OPTIONS=print_stacktrace=1;LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/sanitizers/lsan.supp")
endforeach()
