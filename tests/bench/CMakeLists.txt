# SPDX-License-Identifier: MIT
# Instructions per control step, counted by valgrind's callgrind (deterministic: the same binary
# and inputs give the same count). Reported in the README; the tests assert only what is exact
# enough to assert: the cost does not grow with N, and stays inside a budget.
add_executable(bench_step bench_step.c)
target_link_libraries(bench_step PRIVATE servo_core)
target_compile_options(bench_step PRIVATE -Wall -Wextra -Werror)

find_program(VALGRIND_EXE valgrind)
if(NOT VALGRIND_EXE)
  if(SERVO_REQUIRE_ALL)
    message(FATAL_ERROR "valgrind not found: the bench suite needs it (apt-get install valgrind)")
  endif()
  message(WARNING "valgrind not found: bench suite skipped (apt-get install valgrind)")
  return()
endif()

# The instruction budget is asserted for optimised builds only (the test preset's
# RelWithDebInfo is -O2); an -O0 build still checks that the cost does not grow with N.
if(CMAKE_BUILD_TYPE MATCHES "^(Release|RelWithDebInfo|MinSizeRel)$")
  set(BENCH_BUDGET 600)
else()
  set(BENCH_BUDGET 0)
endif()
add_test(NAME bench.instructions_per_step
  COMMAND ${CMAKE_COMMAND} -DVALGRIND=${VALGRIND_EXE} -DBENCH=$<TARGET_FILE:bench_step>
          -DBUDGET=${BENCH_BUDGET} -DSERVO_SIM=$<TARGET_FILE:servo_sim>
          -DSESSION=${PROJECT_SOURCE_DIR}/tests/app/data/session.log
          -DOUT=${CMAKE_CURRENT_BINARY_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/callgrind_steps.cmake)
set_tests_properties(bench.instructions_per_step PROPERTIES LABELS bench TIMEOUT 600)

add_custom_target(bench
  COMMAND ${CMAKE_CTEST_COMMAND} -L bench -V
  DEPENDS bench_step
  USES_TERMINAL)
