# SPDX-License-Identifier: MIT
# cmake -DSERVO_SIM=... -DGNUPLOT=... -DPLOTS=<this dir> -DOUT=<figures dir> [-DDOCS=<docs/figures>]
#       [-DPYTHON=<python3>: also the Q-filter benchmark's figure]
#       -P make_figures.cmake
# Runs the scenarios with servo_sim (CSV traces under OUT/data), then the gnuplot scripts.
cmake_minimum_required(VERSION 3.25)
file(MAKE_DIRECTORY ${OUT}/data)

function(sim_json var)
  execute_process(COMMAND ${SERVO_SIM} ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out
                  ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "servo_sim ${ARGN}: ${err}")
  endif()
  set(${var} "${out}" PARENT_SCOPE)
endfunction()

# plot(script "var='value'" ...): one gnuplot -e per assignment (a ';' would split a CMake list).
function(plot script)
  set(args -e "dir='${PLOTS}/'")
  foreach(a IN LISTS ARGN)
    list(APPEND args -e "${a}")
  endforeach()
  execute_process(COMMAND ${GNUPLOT} ${args} ${PLOTS}/${script}
                  RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "gnuplot ${script}: ${err}")
  endif()
endfunction()

# Figures 1-5: the paper's five cases, s[k] against the bounds servo_sim computes.
foreach(i 1 2 3 4 5)
  set(csv ${OUT}/data/paper-case${i}.csv)
  sim_json(j run --scenario paper-case${i} --csv ${csv})
  foreach(key AL QSM MDR eps delta)
    string(JSON ${key} GET "${j}" ${key})
  endforeach()
  plot(s_band.gp "csv='${csv}'" "out='${OUT}/fig${i}_paper_case${i}_s.png'" "al=${AL}" "qsm=${QSM}" "mdr=${MDR}" "ncase=${i}" "eps=${eps}" "delta=${delta}")
endforeach()

# Figure 7: positioning on the pmslm axis.
set(csv ${OUT}/data/pmslm-positioning.csv)
sim_json(j run --scenario pmslm-positioning --csv ${csv})
plot(positioning.gp "csv='${csv}'" "out='${OUT}/fig7_pmslm_positioning.png'")

# Figures 8, 9 and the learning curve: tracking with SMC, SMRC and the PID in one run each.
sim_json(j run --scenario pmslm-tracking-smc --compare smc,smrc,pid --csv ${OUT}/data/pmslm-tracking)
string(JSON n_period GET "${j}" compare 0 run N)
math(EXPR k0 "2 * ${n_period}")
plot(histogram.gp "csv='${OUT}/data/pmslm-tracking.smc.csv'" "out='${OUT}/fig8_pmslm_smc_error_histogram.png'" "k0=${k0}" "title_text='SMC (16) on the pmslm axis: steady tracking error (periods 3..8)'")
plot(histogram.gp "csv='${OUT}/data/pmslm-tracking.smrc.csv'" "out='${OUT}/fig9_pmslm_smrc_error_histogram.png'" "k0=${k0}" "title_text='SMRC (18) on the pmslm axis: steady tracking error (periods 3..8)'")
string(JSON windows LENGTH "${j}" compare 0 run rms_e_mm)
set(rows "# period smc_mm smrc_mm pid_mm (RMS of e per period)\n")
math(EXPR last "${windows} - 1")
foreach(w RANGE ${last})
  set(line "")
  foreach(c 0 1 2)
    string(JSON v GET "${j}" compare ${c} run rms_e_mm ${w})
    set(line "${line} ${v}")
  endforeach()
  math(EXPR p "${w} + 1")
  set(rows "${rows}${p}${line}\n")
endforeach()
file(WRITE ${OUT}/data/learning.dat "${rows}")
plot(learning.gp "dat='${OUT}/data/learning.dat'" "out='${OUT}/fig10_pmslm_rms_per_period.png'")

# Figure 11: the Q filter benchmark (issue 12): steady RMS against encoder noise.
if(PYTHON)
  execute_process(COMMAND ${PYTHON} ${PLOTS}/qfilter_bench.py ${SERVO_SIM} ${OUT}/data
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "qfilter_bench.py: ${err}")
  endif()
  plot(qfilter.gp "dat='${OUT}/data/qfilter_noise.dat'" "out='${OUT}/fig11_qfilter_noise.png'")
endif()

if(DOCS)
  file(GLOB pngs ${OUT}/*.png)
  file(COPY ${pngs} DESTINATION ${DOCS})
endif()
message(STATUS "figures written to ${OUT}")
