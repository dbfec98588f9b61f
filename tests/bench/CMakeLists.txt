# SPDX-License-Identifier: MIT
# Instructions per control step, counted by valgrind's callgrind (deterministic: the same binary
# and inputs give the same count). Reported in the README; the tests assert only what is exact
# enough to assert: the cost does not grow with N, and stays inside a budget.
add_executable(bench_step bench_step.c)
target_link_libraries(bench_step PRIVATE servo_core)
target_compile_options(bench_step PRIVATE -Wall -Wextra -Werror)

# Soak (issue 11): tracking on the paper plant with encoder noise and a slowly drifting
# disturbance, the drive's own law, band and meter (soak.c says what is checked and why).
# `soak` runs 10^8 ticks and prints the summary (not in the default test run); the short
# version (10^6 ticks, about 1 s) is the bench test below and asserts only what is
# deterministic: no NaN, no band violation, the memory-ring bound.
add_executable(servo_soak soak.c)
target_link_libraries(servo_soak PRIVATE servo_app sim_plant servo_core m)
target_compile_options(servo_soak PRIVATE -Wall -Wextra -Wshadow -Werror)
add_test(NAME bench.soak_short
  COMMAND servo_soak --steps 1000000 --sample-every 100000 --rss-every 100000)
set_tests_properties(bench.soak_short PROPERTIES LABELS bench TIMEOUT 60)
add_custom_target(soak
  COMMAND servo_soak --steps 100000000 --sample-every 1000000 --rss-every 10000000 --check-rss
  DEPENDS servo_soak
  USES_TERMINAL VERBATIM)

# Mutation testing (issue 11; not in the default test run): mutation/mutants.json applied one at
# a time to a private copy of the tree under ${CMAKE_BINARY_DIR}/mutation (the sources here are
# never written), each rebuilt incrementally and run against ctest -L 'unit|app|sim'.
# SERVO_MUTATION_REV=<commit> takes the sources from that commit (git archive) instead of the
# working tree, e.g. while someone is editing firmware/.
set(SERVO_MUTATION_REV "" CACHE STRING "Commit the mutation target copies (empty: the working tree)")
add_custom_target(mutation
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/mutation/run_mutation.py
          --source ${PROJECT_SOURCE_DIR} --work ${CMAKE_BINARY_DIR}/mutation
          --mutants ${CMAKE_CURRENT_SOURCE_DIR}/mutation/mutants.json
          --report ${CMAKE_BINARY_DIR}/mutation/report.json
          "$<$<BOOL:${SERVO_MUTATION_REV}>:--rev=${SERVO_MUTATION_REV}>"
  USES_TERMINAL VERBATIM COMMAND_EXPAND_LISTS)

# The mutant list is current: every mutant's snippet occurs exactly once in the sources (a stale
# one would be reported, not run, by the campaign above; this keeps the list in step with edits).
add_test(NAME bench.mutation_list_current
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/mutation/run_mutation.py --check-anchors
          --source ${PROJECT_SOURCE_DIR} --mutants ${CMAKE_CURRENT_SOURCE_DIR}/mutation/mutants.json)
set_tests_properties(bench.mutation_list_current PROPERTIES LABELS "bench" PASS_REGULAR_EXPRESSION "stale=0\n")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/mutants_stale.json [[[
 {"id": "fx.gone", "file": "firmware/src/smrc.c", "from": "no such snippet in smrc.c", "to": "x", "what": "stale"},
 {"id": "fx.file", "file": "firmware/src/no_such_file.c", "from": "x", "to": "y", "what": "stale"}
]
]])
add_test(NAME bench.mutation_list_check_names_stale_mutants
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/mutation/run_mutation.py --check-anchors
          --source ${PROJECT_SOURCE_DIR} --mutants ${CMAKE_CURRENT_BINARY_DIR}/mutants_stale.json)
set_tests_properties(bench.mutation_list_check_names_stale_mutants PROPERTIES LABELS "bench"
  PASS_REGULAR_EXPRESSION "stale: fx.gone: firmware/src/smrc.c: snippet found 0 times\nstale: fx.file: firmware/src/no_such_file.c: no such file\nmutants=2 stale=2\n")

# The any-axis table (issue 17; not in the default test run, about 2 min): every axis of the
# table identified from the plant, then SMRC, SMC and the tuned PID with that model and the
# design step's defaults. Prints the markdown table the README shows; writes it, the JSON and the
# README's figure (docs/figures/fig12_axes_rms.png is a copy) under ${CMAKE_BINARY_DIR}/axes_bench.
add_custom_target(axes_bench
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/axes_bench
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/axes/axes_bench.py $<TARGET_FILE:servo_sim>
          --out ${CMAKE_BINARY_DIR}/axes_bench/axes.md --json ${CMAKE_BINARY_DIR}/axes_bench/axes.json
          --plot ${CMAKE_BINARY_DIR}/axes_bench/fig12_axes_rms.png
  DEPENDS servo_sim
  USES_TERMINAL VERBATIM)

# Issue 18's commissioning benchmark: servo_sim commission on every axis of the any-axis table, then
# the tracking with the commissioned parameters against the offline identified model's.
add_custom_target(commission_bench
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/commission_bench
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/commission/commission_bench.py $<TARGET_FILE:servo_sim>
          --out ${CMAKE_BINARY_DIR}/commission_bench/commission.md
          --json ${CMAKE_BINARY_DIR}/commission_bench/commission.json
  DEPENDS servo_sim
  USES_TERMINAL VERBATIM)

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

# The safety envelope's long run (issue 16; tests/fault/test_envelope.cpp): 2000 random sessions of
# 20 s per plant. Here, not beside the test, so that no suite's build (the mutation runner builds
# every target of the suite folders) runs it.
add_custom_target(envelope_long
  COMMAND test_envelope --gtest_filter=Plants/EnvelopeP.RandomSessions* --sessions 2000 --seed 0x16016
  WORKING_DIRECTORY ${CMAKE_BINARY_DIR}/tests/fault
  DEPENDS test_envelope USES_TERMINAL
  COMMENT "Safety envelope: 2000 random sessions of 20 s per plant")
