# libFuzzer targets (`servo fuzz`, README "Fuzzing"): every message decode path of the nodes and the
# scenario loader. Configured only with -DHDD_FUZZ=ON and clang (a separate build directory, build-fuzz/):
# the whole project is then compiled with -fsanitize=fuzzer-no-link,address,undefined.
add_library(hdd_fuzz_common STATIC ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_common.cpp)
target_link_libraries(hdd_fuzz_common PUBLIC hdd_scenario hdd_transport)
target_compile_definitions(hdd_fuzz_common PUBLIC HDD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
function(hdd_fuzz_target name)
  add_executable(fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/${name}_fuzz.cpp)
  target_link_libraries(fuzz_${name} PRIVATE hdd_fuzz_common)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  list(APPEND HDD_FUZZ_TARGETS fuzz_${name})
  set(HDD_FUZZ_TARGETS ${HDD_FUZZ_TARGETS} PARENT_SCOPE)
endfunction()
hdd_fuzz_target(plant_control)
hdd_fuzz_target(controller)
hdd_fuzz_target(refgen)
hdd_fuzz_target(monitor_ingest)
hdd_fuzz_target(replay_log)
hdd_fuzz_target(decode)
hdd_fuzz_target(scenario)
# Writes the seed corpus (tests/fuzz/corpus/<target>/) from valid messages and the repository's scenarios.
add_executable(fuzz_seeds ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE hdd_fuzz_common)
add_custom_target(hdd_fuzz_all DEPENDS ${HDD_FUZZ_TARGETS} fuzz_seeds)
