find_package(GTest REQUIRED)
include(GoogleTest)

# Real data from Debian packages (mricron-data, libcgal-demo); tests skip when a
# file is missing unless HORD_REQUIRE_REAL_DATA=1 (as in CI), where they fail.
set(HORD_AAL "/usr/share/mricron/templates/aal.nii.gz" CACHE FILEPATH "aal atlas")
set(HORD_CGAL_DATA_TAR "/usr/share/doc/libcgal-dev/data.tar.gz" CACHE FILEPATH "CGAL data tarball")
set(HORD_LIVER "${CMAKE_BINARY_DIR}/data/liver.inr.gz")
if(EXISTS ${HORD_CGAL_DATA_TAR} AND NOT EXISTS ${HORD_LIVER})
  file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/data)
  execute_process(COMMAND tar xzf ${HORD_CGAL_DATA_TAR} -C ${CMAKE_BINARY_DIR}/data --strip-components=2
                          data/images/liver.inr.gz
                  RESULT_VARIABLE tar_result)
endif()

file(GLOB HORD_TEST_SUPPORT CONFIGURE_DEPENDS support/*.cpp)
add_library(hord_test_support STATIC ${HORD_TEST_SUPPORT})
target_include_directories(hord_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(hord_test_support PUBLIC hord GTest::gtest)
target_compile_definitions(hord_test_support PUBLIC
  HORD_AAL_PATH="${HORD_AAL}" HORD_LIVER_PATH="${HORD_LIVER}"
  HORD_CLI_PATH="$<TARGET_FILE:hord_cli>" HORD_TESTTOOL_PATH="$<TARGET_FILE:hord_testtool>"
  HORD_TEST_TMP="${CMAKE_BINARY_DIR}/test_tmp")
target_compile_options(hord_test_support PRIVATE ${HORD_WARNINGS})
file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/test_tmp)

# A command-line helper for the Python round-trip tests and for measurements:
# writes sample meshes with known contents, runs the reference voxel mesher.
file(GLOB HORD_TESTTOOL_SOURCES CONFIGURE_DEPENDS tools/*.cpp)
add_executable(hord_testtool ${HORD_TESTTOOL_SOURCES})
target_link_libraries(hord_testtool PRIVATE hord_test_support CLI11::CLI11)
target_compile_options(hord_testtool PRIVATE ${HORD_WARNINGS})

# One executable per test file; tests named *_realdata_* need aal/liver.
file(GLOB HORD_TEST_SOURCES CONFIGURE_DEPENDS test_*.cpp)
foreach(src ${HORD_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE hord_test_support GTest::gtest_main)
  target_compile_options(${name} PRIVATE ${HORD_WARNINGS})
  add_dependencies(${name} hord_cli hord_testtool)
  if(name MATCHES "facet_tags")  # reads the .h5 of .xdmf output back
    target_link_libraries(${name} PRIVATE HDF5::HDF5)
  endif()
  if(name MATCHES "realdata")
    set(lbl "realdata")
  else()
    set(lbl "unit")
  endif()
  gtest_discover_tests(${name} PROPERTIES LABELS ${lbl} DISCOVERY_TIMEOUT 60)
endforeach()

# Round trips through real readers (Debian's python3-meshio, python3-gmsh, python3-vtk9).
file(GLOB HORD_PY_TESTS CONFIGURE_DEPENDS python/test_*.py)
foreach(py ${HORD_PY_TESTS})
  get_filename_component(name ${py} NAME_WE)
  add_test(NAME py_${name}
           COMMAND /usr/bin/python3 ${py} --hord $<TARGET_FILE:hord_cli>
                   --testtool $<TARGET_FILE:hord_testtool> --tmp ${CMAKE_BINARY_DIR}/test_tmp)
  set_tests_properties(py_${name} PROPERTIES LABELS python)
endforeach()

# The solved FE example (docs/fe-example.md, docs/fe_example.py) on a small
# phantom: hord's XDMF and CGAL Mesh_3's mesh (bench/cgal_mesh3, when built)
# read by dolfinx, CG + AMG. Exit 77 (skipped) where python3-dolfinx is missing.
add_test(NAME py_fe_example
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/docs/fe_example.py
                 --hord $<TARGET_FILE:hord_cli> --testtool $<TARGET_FILE:hord_testtool>
                 --cgal ${CMAKE_BINARY_DIR}/bin/cgal_mesh3 --to-inr ${CMAKE_BINARY_DIR}/bin/to_inr
                 --phantom nested --size 32 --hord-args "--angle 15 --hausdorff 1"
                 --tmp ${CMAKE_BINARY_DIR}/test_tmp/fe_example)
set_tests_properties(py_fe_example PROPERTIES LABELS python SKIP_RETURN_CODE 77)
