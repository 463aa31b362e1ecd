# The Python module `hord`: the package python/hord (pure Python: Mesh,
# to_meshio, argument checks) over the extension hord._hord (pybind11, linking
# the static library hord). Both land in ${CMAKE_BINARY_DIR}/python/hord, so
# PYTHONPATH=${CMAKE_BINARY_DIR}/python makes `import hord` work
# (scripts/setup.sh installs a .pth for that; setup.py builds a wheel).
set(HORD_PY_PACKAGE ${CMAKE_BINARY_DIR}/python/hord)

pybind11_add_module(_hord hord_module.cpp)
target_link_libraries(_hord PRIVATE hord)
target_include_directories(_hord PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_options(_hord PRIVATE ${HORD_WARNINGS})
# The static library's symbols stay inside the module.
target_link_options(_hord PRIVATE -Wl,--exclude-libs,ALL)
set_target_properties(_hord PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${HORD_PY_PACKAGE})

file(GLOB HORD_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hord/*.py)
set(HORD_PY_COPIES)
foreach(py ${HORD_PY_SOURCES})
  get_filename_component(name ${py} NAME)
  add_custom_command(OUTPUT ${HORD_PY_PACKAGE}/${name}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${py} ${HORD_PY_PACKAGE}/${name}
                     DEPENDS ${py} COMMENT "python/hord/${name}")
  list(APPEND HORD_PY_COPIES ${HORD_PY_PACKAGE}/${name})
endforeach()
add_custom_target(hord_python ALL DEPENDS ${HORD_PY_COPIES} _hord)

# pytest (Debian python3-pytest), CTest label `python`.
if(HORD_BUILD_TESTS)
  add_test(NAME py_module
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(py_module PROPERTIES LABELS python
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;HORD_CLI=$<TARGET_FILE:hord_cli>;HORD_TEST_TMP=${CMAKE_BINARY_DIR}/test_tmp/py_module")
endif()
