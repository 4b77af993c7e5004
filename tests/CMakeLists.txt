# One GoogleTest executable per library folder, built from tests/<folder>/*_test.cpp; every test
# case is registered with ctest by gtest_discover_tests. Integration tests (tests/integration) launch
# the real processes in a private network namespace and carry the ctest label "integration".
set(HDD_TEST_DATA_DIR ${CMAKE_SOURCE_DIR})
function(hdd_unit_tests folder libs)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*_test.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(test_${folder} ${sources})
  target_link_libraries(test_${folder} PRIVATE ${libs} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(test_${folder} PRIVATE HDD_SOURCE_DIR="${CMAKE_SOURCE_DIR}" HDD_BINARY_DIR="${CMAKE_BINARY_DIR}")
  gtest_discover_tests(test_${folder} WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                       PROPERTIES LABELS ${folder} ${ARGN})
endfunction()
# Each folder's tests link only the libraries they test, so work in progress elsewhere cannot stop them.
hdd_unit_tests(common hdd_common)
hdd_unit_tests(plant "hdd_plant")
# Laws are tested on real plant models (their design model and a closed loop), so the tests link plant.
hdd_unit_tests(controller "hdd_controller;hdd_plant;hdd_monitor")
hdd_unit_tests(refgen "hdd_refgen;hdd_plant")
hdd_unit_tests(monitor hdd_monitor)
hdd_unit_tests(scenario "hdd_scenario")
hdd_unit_tests(experiments "hdd_experiments;hdd_tuning")
# servo import-law (tools/import_law.*): its tests write .mat files with matio and load the law they import.
hdd_unit_tests(tools "hdd_import_law;hdd_controller;hdd_plant;PkgConfig::MATIO")
hdd_unit_tests(transport "hdd_transport;hdd_scenario")
# The CPU shield (launch/cpu_shield.hpp) on a fake cgroup and proc tree; its one test on the machine's
# cpusets runs only as root and carries the ctest label "root".
hdd_unit_tests(cpu_shield "hdd_cpu_shield")
# The launcher's library: its tests spawn only /bin/true, /bin/false, sleep and sh (none of the processes).
hdd_unit_tests(launch hdd_launch)
hdd_unit_tests(processes "hdd_processes")
hdd_unit_tests(integration "hdd_scenario;hdd_transport" TIMEOUT 240 RUN_SERIAL TRUE)
# The report's browser test decodes Chromium's screenshot (libpng).
find_package(PNG REQUIRED)
target_link_libraries(test_integration PRIVATE PNG::PNG)
add_dependencies(test_tools hddservo_import_law)  # TheCommandExitsTwoOnEveryRefusal runs it
# Law plugins that must be refused or caught (tests/plugins), beside the example plugin (examples/).
foreach(p allocating_plugin other_version_plugin no_entry_plugin)
  add_library(test_${p} MODULE ${CMAKE_CURRENT_SOURCE_DIR}/plugins/${p}.cpp)
  target_include_directories(test_${p} PRIVATE ${CMAKE_SOURCE_DIR})
  set_target_properties(test_${p} PROPERTIES CXX_VISIBILITY_PRESET hidden)
  add_dependencies(test_controller test_${p})
  add_dependencies(test_scenario test_${p})
endforeach()
add_dependencies(test_controller pd_lead_plugin)
add_dependencies(test_scenario pd_lead_plugin)
add_dependencies(test_scenario hddservo_sim)  # law_plugin_test runs servo sim
add_dependencies(test_tools hddservo_sim hddservo_loop)  # the tutorial test (docs/your_own_law.md) runs them
add_dependencies(test_experiments hddservo_reproduce_shim hddservo_tune)  # ShimExperiment.TheToolRefuses..., LawTuning.TheToolRefuses... run them
add_dependencies(test_integration pd_lead_plugin test_allocating_plugin)  # law_plugin_launch_test launches them
# The CPU shield on this machine's cpusets for a second (tests/cpu_shield/shield_on_this_machine.cpp):
# label "root"; it skips unless root, with no shield in place and no other run's loop on CPU 1.
add_executable(test_cpu_shield_root ${CMAKE_CURRENT_SOURCE_DIR}/cpu_shield/shield_on_this_machine.cpp)
target_link_libraries(test_cpu_shield_root PRIVATE hdd_cpu_shield GTest::gtest GTest::gtest_main)
gtest_discover_tests(test_cpu_shield_root WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60
                     PROPERTIES LABELS "cpu_shield;root" RUN_SERIAL TRUE TIMEOUT 60)
# The measurement pages (docs/measurements/*.md) are generated from the tools' JSON (tools/measurements):
# the generator on fixtures in the tools' formats, and the committed pages against what their JSON gives.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME Measurements.GeneratorOnTheToolsFormats
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/tools/measurements_test.py)
add_test(NAME Measurements.CommittedPagesAreWhatTheirJsonGives
         COMMAND Python3::Interpreter ${CMAKE_SOURCE_DIR}/tools/measurements --check)
set_tests_properties(Measurements.GeneratorOnTheToolsFormats Measurements.CommittedPagesAreWhatTheirJsonGives
                     PROPERTIES LABELS docs)
# tools/bench_rt: every trio placement it launches is a scenario the loader takes (servo sim runs each).
add_test(NAME BenchRt.EveryPlacementOfTheTrioLoads
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/tools/bench_rt_test.py $<TARGET_FILE:hddservo_sim>)
# tools/mutate --refit: fragments re-anchored after a reformatting.
add_test(NAME Mutate.RefitReanchorsFragmentsThatMovedByWhitespace
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/tools/mutate_refit_test.py)
