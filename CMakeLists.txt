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

find_package(PkgConfig REQUIRED)
pkg_check_modules(LCM REQUIRED IMPORTED_TARGET lcm)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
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
target_include_directories(hdd_lcmtypes INTERFACE ${LCM_GEN_DIR}/cpp)
# lcm-gen's C++ coders write doubles through int64_t pointer casts, which breaks strict aliasing: at -O3
# a message value-initialised and then decoded in the same function read back its zeros (found by the
# lockstep test; tests/transport checks it). Everything that includes the generated headers is compiled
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

# A library per folder from the .cpp files in it, except main.cpp (the process wiring).
# Globbing keeps a new law or model a one-file change; CONFIGURE_DEPENDS re-globs on each build.
function(hdd_folder_library name folder)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/${folder}/*.cpp)
  list(FILTER sources EXCLUDE REGEX ".*/main\\.cpp$")
  list(FILTER sources EXCLUDE REGEX ".*/lcm_[^/]*\\.cpp$")
  add_library(${name} STATIC ${sources})
  target_include_directories(${name} PUBLIC ${CMAKE_SOURCE_DIR})
endfunction()

hdd_folder_library(hdd_common common)
target_link_libraries(hdd_common PUBLIC Eigen3::Eigen yaml-cpp nlohmann_json::nlohmann_json Threads::Threads)

# LCM-facing code (files named lcm_*.cpp in any folder): the only library that includes LCM.
file(GLOB COMMON_LCM_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/*/lcm_*.cpp)
add_library(hdd_transport STATIC ${COMMON_LCM_SOURCES})
target_link_libraries(hdd_transport PUBLIC hdd_common hdd_monitor hdd_lcmtypes spdlog::spdlog)

hdd_folder_library(hdd_plant plant)
target_link_libraries(hdd_plant PUBLIC hdd_common)
hdd_folder_library(hdd_refgen refgen)
target_link_libraries(hdd_refgen PUBLIC hdd_common hdd_plant)
hdd_folder_library(hdd_controller controller)
target_link_libraries(hdd_controller PUBLIC hdd_common hdd_plant)
hdd_folder_library(hdd_monitor monitor)
target_link_libraries(hdd_monitor PUBLIC hdd_common)
# The scenario layer: one scenario file -> plant, refgen, controller and pass criteria; used by
# `servo sim`, `servo reproduce` and the process mains alike.
hdd_folder_library(hdd_scenario scenario)
# Experiments (paper and benchmark reproductions tying plant, refgen and controller together) in
# experiments/, compiled into the scenario library.
file(GLOB EXPERIMENT_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/experiments/*.cpp)
target_sources(hdd_scenario PRIVATE ${EXPERIMENT_SOURCES})
target_link_libraries(hdd_scenario PUBLIC hdd_plant hdd_refgen hdd_controller hdd_monitor)

function(hdd_process name folder)
  add_executable(${name} ${CMAKE_SOURCE_DIR}/${folder}/main.cpp)
  target_link_libraries(${name} PRIVATE hdd_scenario hdd_transport spdlog::spdlog CLI11::CLI11)
endfunction()
hdd_process(hddservo_plant plant)
hdd_process(hddservo_refgen refgen)
hdd_process(hddservo_controller controller)
hdd_process(hddservo_monitor monitor)

add_subdirectory(tools)
add_subdirectory(tests)
add_subdirectory(bench)
