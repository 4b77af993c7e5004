# Google Benchmark kernels. Each file compares side by side in one run and reports the comparison as a
# counter (a ratio against its baseline, or a fraction of the sample period), printed by `servo bench`.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
if(bench_sources)
  add_executable(hddservo_bench ${bench_sources})
  target_link_libraries(hddservo_bench PRIVATE hdd_experiments hdd_transport benchmark::benchmark benchmark::benchmark_main)
  target_compile_definitions(hddservo_bench PRIVATE HDD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()
