# SPDX-License-Identifier: MIT
# One fuzz campaign (cmake -P): -DFUZZER=binary -DNAME=target -DCORPUS=committed corpus
# -DREGRESS=regression inputs -DWORK=scratch dir -DRUNS=inputs -DMAX_LEN=bytes [-DLONG=1].
# 1. Replays every file in REGRESS (crashes found earlier, fixed since): each must pass.
# 2. Runs RUNS inputs with -seed=1 (and -use_cmp=0: below) from CORPUS. New inputs go to WORK, never into the source tree.
#    ctest (LONG unset): WORK is emptied first, so the run is the same every time. LONG=1 (the
#    `fuzz` build target) keeps WORK across runs, seeded from CORPUS, and prints how to merge.
# Prints executions, exec/s, coverage and corpus size; fails on any crash, leak, UB or invariant.
foreach(v FUZZER NAME CORPUS REGRESS WORK RUNS MAX_LEN)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "run_fuzz.cmake: -D${v}= missing")
  endif()
endforeach()

file(GLOB regress_inputs ${REGRESS}/*)
if(regress_inputs)
  list(LENGTH regress_inputs n_regress)
  execute_process(COMMAND ${FUZZER} ${regress_inputs} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
  if(NOT rc EQUAL 0)
    message("${out}")
    message(FATAL_ERROR "fuzz.${NAME}: a regression input fails again (status ${rc})")
  endif()
  message(STATUS "fuzz.${NAME}: ${n_regress} regression inputs replayed, all pass")
endif()

if(NOT LONG)
  file(REMOVE_RECURSE ${WORK})
endif()
file(MAKE_DIRECTORY ${WORK} ${WORK}-artifacts)
set(dirs ${WORK})
if(EXISTS ${CORPUS})
  list(APPEND dirs ${CORPUS})
endif()
# Comparison operands (libFuzzer's -use_cmp) include pointers, which ASLR changes from run to run:
# the short campaign goes without them so it is the same every time; the long one uses them.
set(extra -use_cmp=0)
if(LONG)
  set(extra -use_cmp=1)
endif()
string(TIMESTAMP t0 "%s")
execute_process(
  COMMAND ${FUZZER} -runs=${RUNS} -seed=1 -max_len=${MAX_LEN} ${extra} -print_final_stats=1
          -artifact_prefix=${WORK}-artifacts/ ${dirs}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE out)
string(TIMESTAMP t1 "%s")
math(EXPR secs "${t1} - ${t0}")

# libFuzzer's last status line: "#N DONE cov: C ft: F corp: K/SIZE ..." and the final stats.
set(done "")
string(REGEX MATCH "#[0-9]+[\t ]+DONE[^\n]*" done "${out}")
string(REGEX MATCH "stat::number_of_executed_units: *[0-9]+" execs "${out}")
string(REGEX MATCH "stat::average_exec_per_sec: *[0-9]+" eps "${out}")
string(REGEX REPLACE ".*: *" "" execs "${execs}")
string(REGEX REPLACE ".*: *" "" eps "${eps}")
string(REGEX MATCH "cov: [0-9]+" cov "${done}")
string(REGEX MATCH "corp: [0-9]+/[0-9]+[a-zA-Z]*" corp "${done}")
if(NOT rc EQUAL 0)
  string(LENGTH "${out}" len)
  if(len GREATER 20000)
    math(EXPR from "${len} - 20000")
    string(SUBSTRING "${out}" ${from} 20000 out)
  endif()
  message("${out}")
  message(FATAL_ERROR "fuzz.${NAME}: the campaign failed (status ${rc}); the input is in ${WORK}-artifacts/")
endif()
message("fuzz.${NAME}: executions ${execs}, ${eps} exec/s, ${cov} (edges), ${corp} (corpus inputs/bytes), "
        "0 crashes, ${secs} s")
if(LONG)
  message("fuzz.${NAME}: to keep what it found: ${FUZZER} -merge=1 ${CORPUS} ${WORK}")
endif()
