# Benchmarks (not run by ./asv test): see docs/benchmarks.md.
file(GLOB ASV_BENCH_SRC CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
foreach(src ${ASV_BENCH_SRC})
  get_filename_component(n ${src} NAME_WE)
  add_executable(asv_bench_${n} ${src})
  target_link_libraries(asv_bench_${n} PRIVATE asv_common)
endforeach()
