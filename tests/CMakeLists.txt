# SPDX-License-Identifier: MIT
# ctest suites. Labels: unit, sim, app, can, cross, pil, fuzz, bench (+ sanitize on the copies).
find_package(GTest QUIET)
if(NOT GTest_FOUND)
  if(SERVO_REQUIRE_ALL)
    message(FATAL_ERROR "GoogleTest not found (Debian: apt-get install libgtest-dev)")
  endif()
  message(WARNING "GoogleTest not found: the gtest suites are skipped (apt-get install libgtest-dev)")
  return()
endif()
include(GoogleTest)

find_package(Eigen3 3.3 QUIET NO_MODULE)
if(NOT Eigen3_FOUND)
  if(SERVO_REQUIRE_ALL)
    message(FATAL_ERROR "Eigen3 not found (Debian: apt-get install libeigen3-dev)")
  endif()
  message(WARNING "Eigen3 not found: the Eigen reference tests are skipped (apt-get install libeigen3-dev)")
endif()

# Every suite folder: a missing one is a configure error, never a silently smaller run (a suite
# whose tool is missing skips itself, and says so, or fails under SERVO_REQUIRE_ALL).
foreach(suite unit paper sim app can fault fuzz pil bench cross docs)
  add_subdirectory(${suite})
endforeach()
