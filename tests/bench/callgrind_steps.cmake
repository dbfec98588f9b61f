# SPDX-License-Identifier: MIT
# Instructions per tick of each law for N = 1, 400, 10000 under callgrind, as a markdown table.
# Asserted: for each law the count at N = 10000 equals the count at N = 400 within 2 %
# (the law is O(1) in N: only the ring index changes), and every count is under a budget of
# BUDGET instructions (600 for x86-64 -O2; 0 = not asserted, for unoptimised builds); a filtered
# period read (the -fir laws, issue 12) is O(taps) on top: law (18) 2 BUDGET (fir13 with a
# fractional period walks 18 ring samples into 5 sums, about 28 instructions each, over the paper's
# read), law (4) 3 BUDGET (17 samples of n + 1 floats, each with its c^T x: about 60 each).
set(ticks 2000)
set(budget ${BUDGET})
set(table "| law | N | lag | instructions per tick |\n|---|---|---|---|\n")
set(failed "")
foreach(law smrc2 smc2 arx arx-smc arx-fir3 arx-fir13 arx-fir13-frac smrc2-fir13-frac)
  set(prev "")
  set(law_budget ${budget})
  if(law MATCHES "^arx-fir")
    math(EXPR law_budget "${budget} * 2")
  elseif(law MATCHES "-fir")
    math(EXPR law_budget "${budget} * 3")
  endif()
  foreach(n 1 400 10000)
    set(out ${OUT}/callgrind.${law}.${n}.out)
    execute_process(
      COMMAND ${VALGRIND} --tool=callgrind --callgrind-out-file=${out}
              --toggle-collect=bench_measured ${BENCH} ${law} ${n} ${ticks}
      RESULT_VARIABLE rc OUTPUT_VARIABLE json ERROR_QUIET)
    if(NOT rc EQUAL 0)
      message(FATAL_ERROR "bench_step ${law} ${n} failed (${rc})")
    endif()
    file(STRINGS ${out} summary REGEX "^summary: ")
    string(REGEX REPLACE "^summary: ([0-9]+).*" "\\1" ir "${summary}")
    math(EXPR per "${ir} / ${ticks}")
    string(REGEX REPLACE ".*\"lag\": ([0-9]+).*" "\\1" lag "${json}")
    string(APPEND table "| ${law} | ${n} | ${lag} | ${per} |\n")
    if(law_budget GREATER 0 AND per GREATER law_budget)
      list(APPEND failed "${law} N=${n}: ${per} > ${law_budget}")
    endif()
    if(n EQUAL 10000 AND prev)
      math(EXPR lo "${prev} * 98 / 100")
      math(EXPR hi "${prev} * 102 / 100")
      if(per LESS lo OR per GREATER hi)
        list(APPEND failed "${law}: N=10000 costs ${per}, N=400 costs ${prev}")
      endif()
    endif()
    if(n EQUAL 400)
      set(prev ${per})
    endif()
  endforeach()
endforeach()
# The drive's whole control interrupt (servo_isr with its HAL calls on the host board), averaged
# over the replayed session: HOLD, POSITIONING, TRACKING (SMRC learning), back, DISABLED.
if(SERVO_SIM AND SESSION)
  set(out ${OUT}/callgrind.servo_isr.out)
  execute_process(
    COMMAND ${VALGRIND} --tool=callgrind --callgrind-out-file=${out} --toggle-collect=servo_isr
            ${SERVO_SIM} drive --log ${SESSION} --csv ${OUT}/session_trace.csv
    RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "servo_sim drive under callgrind failed (${rc})")
  endif()
  file(STRINGS ${out} summary REGEX "^summary: ")
  string(REGEX REPLACE "^summary: ([0-9]+).*" "\\1" ir "${summary}")
  file(STRINGS ${OUT}/session_trace.csv rows)
  list(LENGTH rows nrows)
  math(EXPR isr_ticks "${nrows} - 1")
  math(EXPR per "${ir} / ${isr_ticks}")
  string(APPEND table "| servo_isr (drive, session average over ${isr_ticks} ticks) | 400 | 1, 400 | ${per} |\n")
  if(budget GREATER 0)
    math(EXPR isr_budget "${budget} * 3")
    if(per GREATER isr_budget)
      list(APPEND failed "servo_isr: ${per} > ${isr_budget}")
    endif()
  endif()
endif()
message("${table}")
file(WRITE ${OUT}/instructions_per_step.md "${table}")
if(failed)
  message(FATAL_ERROR "bench: ${failed}")
endif()
