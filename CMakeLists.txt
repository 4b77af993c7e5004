cmake_minimum_required(VERSION 3.22)
project(hddservo VERSION 0.1.0 LANGUAGES C CXX)

# Build layout: one library of pure logic per process folder (no LCM, no clock, no file I/O),
# one thin executable per process, and the LCM-facing helpers in their own library so that the
# offline simulator and the unit tests never link a transport.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# No -ffast-math: bit-for-bit determinism between `servo sim` and a lockstep LCM run depends on
# strict IEEE evaluation order, and both paths are compiled with the same flags.
add_compile_options(-Wall -Wextra -Wpedantic -Wno-psabi)
# `servo test` builds with HDDSERVO_WERROR=ON: a warning in the project's own code fails the build. Headers
# of other projects (Eigen, LCM's generated message types, iceoryx, yaml-cpp, spdlog) come in as SYSTEM
# include directories, so that their warnings are not ours.
option(HDDSERVO_WERROR "treat compiler warnings in the project's own code as errors" OFF)
if(HDDSERVO_WERROR)
  add_compile_options(-Werror)
endif()
# `servo fuzz` (tests/fuzz): a clang build of the libraries with libFuzzer's coverage hooks, AddressSanitizer
# and UndefinedBehaviorSanitizer, in its own build directory; only the fuzz targets are configured in it.
option(HDD_FUZZ "build the libFuzzer targets of tests/fuzz (clang only)" OFF)
if(HDD_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -g)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)  # servo import-law: MATLAB .mat files (v5, v7.3)
# servo tune (experiments/law_tuning.hpp): NLopt's derivative-free local methods, C++ API.
pkg_check_modules(NLOPT_CXX IMPORTED_TARGET nlopt_cxx)
if(NOT NLOPT_CXX_FOUND)
  message(FATAL_ERROR "NLopt's C++ library (pkg-config nlopt_cxx) not found: servo tune needs it. "
                      "Install the Debian package libnlopt-cxx-dev (./servo installs it).")
endif()
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
# iceoryx (Debian's libiceoryx-posh-dev 2.0.3): the shared-memory hot path (transport/shm_transport.cpp).
find_package(iceoryx_posh REQUIRED)
find_package(Threads REQUIRED)
find_package(Java COMPONENTS Development)
enable_testing()
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
include(GoogleTest)

# --- message types: C++ headers and a Java jar (for lcm-spy), generated from the same .lcm files ---
file(GLOB LCM_TYPE_FILES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/lcmtypes/*.lcm)
set(LCM_GEN_DIR ${CMAKE_BINARY_DIR}/lcmgen)
set(LCM_CPP_HEADERS)
set(LCM_JAVA_SOURCES)
foreach(lcm_file ${LCM_TYPE_FILES})
  get_filename_component(type_name ${lcm_file} NAME_WE)
  list(APPEND LCM_CPP_HEADERS ${LCM_GEN_DIR}/cpp/hddservo/${type_name}.hpp)
  list(APPEND LCM_JAVA_SOURCES ${LCM_GEN_DIR}/java/hddservo/${type_name}.java)
endforeach()
add_custom_command(
  OUTPUT ${LCM_CPP_HEADERS} ${LCM_JAVA_SOURCES}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${LCM_GEN_DIR}/cpp ${LCM_GEN_DIR}/java
  COMMAND lcm-gen --cpp --cpp-hpath ${LCM_GEN_DIR}/cpp --java --jpath ${LCM_GEN_DIR}/java ${LCM_TYPE_FILES}
  DEPENDS ${LCM_TYPE_FILES}
  COMMENT "lcm-gen: C++ and Java message types")
add_custom_target(lcmtypes_gen DEPENDS ${LCM_CPP_HEADERS})
add_library(hdd_lcmtypes INTERFACE)
add_dependencies(hdd_lcmtypes lcmtypes_gen)
target_include_directories(hdd_lcmtypes SYSTEM INTERFACE ${LCM_GEN_DIR}/cpp)
# lcm-gen's C++ coders write doubles through int64_t pointer casts, which breaks strict aliasing: at -O3
# a message value-initialised and then decoded in the same function reads back its zeros (the lockstep
# test shows it; tests/transport checks it). Everything that includes the generated headers is compiled
# without strict-aliasing assumptions. It changes alias analysis only, not floating-point semantics.
target_compile_options(hdd_lcmtypes INTERFACE -fno-strict-aliasing)
target_link_libraries(hdd_lcmtypes INTERFACE PkgConfig::LCM)
if(Java_FOUND)
  set(LCM_JAR /usr/share/java/lcm.jar)
  set(TYPES_JAR ${CMAKE_BINARY_DIR}/hddservo_types.jar)
  add_custom_command(
    OUTPUT ${TYPES_JAR}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${LCM_GEN_DIR}/classes
    COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -source 8 -target 8 -cp ${LCM_JAR} -d ${LCM_GEN_DIR}/classes ${LCM_JAVA_SOURCES}
    COMMAND ${Java_JAR_EXECUTABLE} cf ${TYPES_JAR} -C ${LCM_GEN_DIR}/classes .
    DEPENDS ${LCM_JAVA_SOURCES}
    COMMENT "javac: message types jar for lcm-spy")
  add_custom_target(lcmtypes_jar ALL DEPENDS ${TYPES_JAR})
endif()

# One library per layer, with its sources listed (a new file is a one-line change here) and linked in the
# direction of the layers only:
#   common                      shared code: config, discretization, linear algebra, loop signals, RT loop
#   plant, controller, refgen,  the process libraries: pure logic, each topped by its node; they link common
#   monitor                     and nothing of each other (a law never sees the plant, the plant no law)
#   report                      the run report page, from a run directory's files (monitor, common)
#   transport                   LCM: message <-> signal translators, the bus, timing reports, monitor ingest
#   scenario                    the composition root: loads a scenario, builds its parts, lockstep sim
#   experiments                 the papers' reproductions (they tie plant, refgen and controller together)
# Executables: one thin main per process in processes/, tools/ for the front end's commands.
function(hdd_library name)
  add_library(${name} STATIC ${ARGN})
  target_include_directories(${name} PUBLIC ${CMAKE_SOURCE_DIR})
endfunction()

hdd_library(hdd_common
  common/config.cpp common/discretize.cpp common/log.cpp common/plant_design.cpp common/plot.cpp common/progress.cpp
  common/rng.cpp common/rt_loop.cpp common/launch_key.cpp)
# The bulk Gaussian draw vectorises its square roots only without errno (their argument is always > 0).
# Files with run-time dispatched clones (target_clones) for AVX-512 must not contract a * b + c into FMA
# (g++ does by default in C++ once the target has FMA, as avx512f implies): their clones must give the
# bits of the scalar, emulator path.
set_source_files_properties(common/rng.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-ffp-contract=off")
target_link_libraries(hdd_common PUBLIC Eigen3::Eigen yaml-cpp nlohmann_json::nlohmann_json Threads::Threads spdlog::spdlog)

hdd_library(hdd_plant
  plant/cnf_vcm_model.cpp plant/disturbance.cpp plant/disturbance_sources.cpp plant/emulator.cpp
  plant/ieej_model.cpp plant/ieej_rro_sequence.cpp plant/linear_model.cpp plant/models.cpp plant/plant_node.cpp plant/safety.cpp plant/sample_clock.cpp
  plant/vcm_emf_model.cpp)
target_link_libraries(hdd_plant PUBLIC hdd_common)
set_source_files_properties(plant/disturbance_sources.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

hdd_library(hdd_refgen
  refgen/planners.cpp refgen/refgen_node.cpp refgen/shim_morris.cpp refgen/streamer.cpp)
target_link_libraries(hdd_refgen PUBLIC hdd_common)

hdd_library(hdd_controller
  controller/cnf.cpp controller/controller_node.cpp controller/fssmc.cpp controller/ieej_baseline.cpp
  controller/law_factory.cpp controller/law_plugin.cpp controller/loop_model.cpp controller/notch.cpp controller/pd_lead.cpp controller/peak_filter.cpp
  controller/peak_identifier.cpp controller/ptos.cpp controller/riccati.cpp controller/runout_compensator.cpp controller/sliding_surface_check.cpp controller/smc.cpp controller/state_space.cpp
  controller/two_dof.cpp controller/velocity_estimator.cpp)
target_link_libraries(hdd_controller PUBLIC hdd_common ${CMAKE_DL_LIBS})  # dl: law plugins (law_plugin.cpp)

hdd_library(hdd_monitor
  monitor/bode.cpp monitor/live_status.cpp monitor/pes_metrics.cpp monitor/pes_plots.cpp monitor/seek_metrics.cpp
  monitor/spectrum.cpp monitor/summary.cpp monitor/summary_record.cpp monitor/trace_builder.cpp)
target_link_libraries(hdd_monitor PUBLIC hdd_common)

# The run report (HTML page from a run directory): reads files, so it is not part of the monitor's statistics.
hdd_library(hdd_report report/report.cpp)
target_link_libraries(hdd_report PUBLIC hdd_monitor hdd_common)

# LCM-facing code: the only library that includes LCM.
hdd_library(hdd_transport
  transport/lcm_bus.cpp transport/lcm_log_reader.cpp transport/loop_transport.cpp transport/monitor_ingest.cpp transport/process.cpp
  transport/bus_relay.cpp transport/control_faults.cpp transport/fault_spec.cpp transport/fault_stage.cpp
  transport/hot_bus.cpp transport/hot_channel_intake.cpp transport/network_namespace.cpp transport/observation_bridge.cpp
  transport/roudi_launch.cpp
  transport/shm_transport.cpp transport/timing_reporter.cpp transport/translators.cpp)
target_link_libraries(hdd_transport PUBLIC hdd_common hdd_plant hdd_monitor hdd_lcmtypes spdlog::spdlog
  PRIVATE iceoryx_posh::iceoryx_posh)

# The composition root: one scenario file -> plant, refgen, controller and pass criteria; `servo sim`.
hdd_library(hdd_scenario scenario/controller_misses.cpp scenario/lockstep.cpp scenario/loop.cpp scenario/run.cpp
            scenario/scenario.cpp)
target_link_libraries(hdd_scenario PUBLIC hdd_plant hdd_refgen hdd_controller hdd_monitor hdd_report)

hdd_library(hdd_experiments
  experiments/across_papers.cpp experiments/cnf_experiment.cpp experiments/fssmc_experiment.cpp
  experiments/ieej_batch.cpp experiments/ieej_cases.cpp experiments/ieej_experiment.cpp
  experiments/ieej_follower_design.cpp experiments/shim_experiment.cpp
  experiments/shim_profile_tables.cpp)
target_link_libraries(hdd_experiments PUBLIC hdd_scenario)
set_source_files_properties(experiments/ieej_batch.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
# servo tune: a law's numbers tuned on the fast simulator under margin constraints (NLopt).
hdd_library(hdd_tuning experiments/law_tuning.cpp)
target_link_libraries(hdd_tuning PUBLIC hdd_experiments PRIVATE PkgConfig::NLOPT_CXX)

if(HDD_FUZZ)
  add_subdirectory(tests/fuzz)
  return()
endif()

# The process executables: processes/<name>_main.cpp wires config, transport, translators and the node;
# the wiring lives outside the process libraries so that none of them includes the scenario loader or LCM.
# What the mains share above scenario and transport (the hot bus from a scenario, the loop processes'
# timing rules, the monitor's run, the refgen's commands) is hdd_processes, so that each main only wires.
hdd_library(hdd_processes
  processes/bridge_process.cpp processes/hot_channels.cpp processes/live_monitor.cpp processes/loop_timing.cpp processes/refgen_commands.cpp)
target_link_libraries(hdd_processes PUBLIC hdd_scenario hdd_transport spdlog::spdlog CLI11::CLI11)
function(hdd_process name node_library)
  add_executable(hddservo_${name} ${CMAKE_SOURCE_DIR}/processes/${name}_main.cpp)
  target_link_libraries(hddservo_${name} PRIVATE ${node_library} hdd_processes hdd_scenario hdd_transport spdlog::spdlog CLI11::CLI11)
endfunction()
hdd_process(plant hdd_plant)
hdd_process(refgen hdd_refgen)
hdd_process(controller hdd_controller)
hdd_process(monitor hdd_monitor)
hdd_process(bridge hdd_transport)
hdd_process(relay hdd_transport)

add_subdirectory(launch)  # the launcher's library: supervision, start-up order, the run record
add_subdirectory(tools)
# Example law plugins (controller/law_plugin_api.hpp): each a folder of its own, built like a user's plugin.
add_subdirectory(examples/pd_lead_plugin)
add_subdirectory(tests)
add_subdirectory(bench)
