# Command-line tools behind ./servo: the offline lockstep simulator, the paper reproductions and the
# launcher that starts the real-time processes.
file(GLOB tool_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_main.cpp)
foreach(src ${tool_sources})
  get_filename_component(stem ${src} NAME_WE)
  string(REPLACE "_main" "" tool ${stem})
  add_executable(hddservo_${tool} ${src})
  target_link_libraries(hddservo_${tool} PRIVATE hdd_scenario hdd_transport spdlog::spdlog CLI11::CLI11)
endforeach()
