find_package(benchmark REQUIRED)
file(GLOB HORD_BENCH_SOURCES CONFIGURE_DEPENDS bench_*.cpp)
foreach(src ${HORD_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE hord benchmark::benchmark)
endforeach()

# Comparison with CGAL Mesh_3 (bench/run_benchmark.sh, docs/benchmark-results.md).
# to_inr: any image hord reads -> CGAL's INR (for CGAL::Image_3).
add_executable(to_inr to_inr.cpp)
target_link_libraries(to_inr PRIVATE hord)
set_target_properties(to_inr PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# cgal_mesh3: CGAL's make_mesh_3 on a labelled image; only with libcgal-dev.
find_package(CGAL QUIET COMPONENTS ImageIO)
if(CGAL_FOUND AND TARGET CGAL::CGAL_ImageIO)
  add_executable(cgal_mesh3 cgal_mesh3.cpp)
  # CGAL's parallel Mesh_3 (--threads N >= 2) needs CGAL_LINKED_WITH_TBB and
  # TBB, which CGAL::TBB_support provides (TBB is found by the top level).
  include(CGAL_TBB_support)
  target_link_libraries(cgal_mesh3 PRIVATE CGAL::CGAL CGAL::CGAL_ImageIO CGAL::TBB_support)
  # Built the way CGAL builds its own Release examples (-O3 -DNDEBUG), whatever
  # the project's flags: CGAL's assertions would otherwise slow it down.
  target_compile_options(cgal_mesh3 PRIVATE $<$<CONFIG:Release>:-O3>)
  target_compile_definitions(cgal_mesh3 PRIVATE $<$<CONFIG:Release>:NDEBUG>)
  set_target_properties(cgal_mesh3 PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
else()
  message(STATUS "CGAL (with ImageIO) not found: bench/cgal_mesh3 is not built")
endif()
