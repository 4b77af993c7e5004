# Command-line tools behind ./servo: the offline lockstep simulator, replay, the paper reproductions and
# the launcher that starts the real-time processes. Listed, one line each.
function(hdd_tool name)
  add_executable(hddservo_${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name}_main.cpp)
  target_link_libraries(hddservo_${name} PRIVATE ${ARGN} spdlog::spdlog CLI11::CLI11)
endfunction()
hdd_tool(sim hdd_experiments)  # --cases: the fast IEEJ simulator (experiments/ieej_cases.hpp)
hdd_tool(replay hdd_scenario hdd_transport)
hdd_tool(launch hdd_launch hdd_report)  # launch/ does the work; its main wires
hdd_tool(shield hdd_cpu_shield)  # servo shield; also the launcher's guardian (launch/cpu_shield.hpp)
add_dependencies(hddservo_launch hddservo_shield)
hdd_tool(rogue hdd_scenario hdd_transport)  # the rogue publisher of --fault rogue:control
hdd_tool(reproduce_cnf hdd_experiments)
hdd_tool(reproduce_fssmc hdd_experiments)
hdd_tool(reproduce_shim hdd_experiments)
hdd_tool(report hdd_scenario)
hdd_tool(summary_keys hdd_monitor)  # summary.json's key list for docs/summary_json.md
hdd_tool(loop hdd_scenario)
hdd_tool(tune hdd_tuning)  # servo tune (experiments/law_tuning.hpp)
# servo import-law: a .mat file's discrete state-space controller as a law: state_space file (matio).
add_library(hdd_import_law STATIC ${CMAKE_CURRENT_SOURCE_DIR}/import_law.cpp)
target_include_directories(hdd_import_law PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(hdd_import_law PUBLIC Eigen3::Eigen PRIVATE PkgConfig::MATIO)
hdd_tool(import_law hdd_import_law)
hdd_tool(reproduce_ieej hdd_experiments)
hdd_tool(design_follower hdd_experiments)  # servo design-follower: the IEEJ follower's law file
hdd_tool(rt_pingpong hdd_transport)
