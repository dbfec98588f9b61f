# SPDX-License-Identifier: MIT
cmake_minimum_required(VERSION 3.25)
project(smrc_servo VERSION 0.1.0 LANGUAGES C CXX)

# Every suite is optional on a user's machine (skipped with a reason when its tool is missing)
# and required in CI: .ci/run exports SERVO_REQUIRE_ALL=1.
if(DEFINED ENV{SERVO_REQUIRE_ALL} AND "$ENV{SERVO_REQUIRE_ALL}")
  set(SERVO_REQUIRE_ALL_DEFAULT ON)
else()
  set(SERVO_REQUIRE_ALL_DEFAULT OFF)
endif()
option(SERVO_REQUIRE_ALL "Fail the configure when an optional suite's tool is missing" ${SERVO_REQUIRE_ALL_DEFAULT})
option(SERVO_SANITIZERS "Build every host test a second time under ASan + UBSan" OFF)
option(SERVO_BUILD_TESTS "Build the ctest suites" ON)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
# Same float results on x86 and Cortex-M4F: no fused multiply-add contraction anywhere.
add_compile_options(-ffp-contract=off)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(ServoTargets)

# Dependencies point one way, down this list read bottom-up: firmware -> hal (headers);
# host_sim/plant (sim_plant) -> firmware; boards -> firmware, hal, and (host, QEMU) sim_plant;
# host_sim's tools -> sim_plant; its programs -> boards/host; tests -> everything.
# (Targets resolve at generate time, so the order below is for reading.)
add_subdirectory(hal)
add_subdirectory(firmware)
if(NOT CMAKE_CROSSCOMPILING)
  add_subdirectory(host_sim/plant)
  add_subdirectory(boards/host)
  add_subdirectory(host_sim)
  if(SERVO_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
  endif()
endif()
