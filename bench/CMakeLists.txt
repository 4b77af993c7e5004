# Google Benchmark kernels. Each benchmark file compares a kernel with its baseline in the same run;
# `servo bench` prints the ratios (tools/bench_ratios.py is not needed: the ratio is computed by
# bench/ratio counters in each file).
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
if(bench_sources)
  add_executable(hddservo_bench ${bench_sources})
  target_link_libraries(hddservo_bench PRIVATE hdd_scenario benchmark::benchmark benchmark::benchmark_main)
endif()
