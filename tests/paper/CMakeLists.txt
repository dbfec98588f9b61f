# SPDX-License-Identifier: MIT
# The paper's simulations (section 5.1) on the host, and the servo_sim command-line contract.
servo_add_gtest(test_paper_cases SOURCES test_paper_cases.cpp DEPENDS sim_tools LABELS sim)

# servo_sim's interface (README, "servo_sim"): JSON keys, nulls, exit status 2 with a reason.

set(D ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(B ${CMAKE_CURRENT_BINARY_DIR})
servo_cli_test(cli.bounds_prints_every_key_for_case3 LABELS sim
  ARGS bounds --rho 0.4 --eps 0.18 --delta 0.1 --Delta 0.2 RC 0
  STDOUT "^{\"rho\": 0.4, \"eps\": 0.18, \"delta\": 0.1, \"Delta\": 0.2, \"U\": 0.2[0-9]*, \"L\": 0.(2|1999)[0-9]*, \"O\": 0.5898[0-9]*, \"AL\": 0.(2|1999)[0-9]*, \"MDR\": 0.5898[0-9]*, \"QSM\": 0.2321[0-9]*")
servo_cli_test(cli.bounds_gives_null_ulo_for_exponential_law LABELS sim
  ARGS bounds --rho 0.4 --eps 0.05 --delta 0 --Delta 0.2 RC 0
  STDOUT "\"U\": null, \"L\": null, \"O\": null, \"AL\": 0.375, \"MDR\": 0.41666[0-9]*, \"QSM\": 0.375")
servo_cli_test(cli.bounds_refuses_rho_one_with_status_2 LABELS sim
  ARGS bounds --rho 1 --eps 0.1 --delta 0.1 --Delta 0.2 RC 2 STDERR "rho_range")
servo_cli_test(cli.bounds_refuses_missing_option_with_status_2 LABELS sim
  ARGS bounds --rho 0.4 --eps 0.1 --delta 0.1 RC 2 STDERR "missing --Delta")
servo_cli_test(cli.bounds_refuses_non_number_with_status_2 LABELS sim
  ARGS bounds --rho 0.4x --eps 0.1 --delta 0.1 --Delta 0.2 RC 2 STDERR "--rho: '0.4x' is not a finite number")
servo_cli_test(cli.bounds_refuses_nan_with_status_2 LABELS sim
  ARGS bounds --rho nan --eps 0.1 --delta 0.1 --Delta 0.2 RC 2 STDERR "not a finite number")
servo_cli_test(cli.tune_lands_in_regime_2_for_paper_gains LABELS sim
  ARGS tune --rho 0.4 --delta 0.1 --Delta 0.2 RC 0 STDOUT "\"QSM_regime\": \"2:max\\(dip,U\\)\"")
servo_cli_test(cli.run_refuses_unknown_scenario_with_status_2 LABELS sim
  ARGS run --scenario paper-case9 RC 2 STDERR "unknown scenario 'paper-case9'")
servo_cli_test(cli.run_refuses_disturbance_file_naming_the_line LABELS sim
  ARGS run --scenario paper-case3 --disturbance csv:${D}/bad_disturbance.csv RC 2
  STDERR "bad_disturbance.csv:4: not a finite number: 'abc'")
servo_cli_test(cli.run_refuses_missing_disturbance_file LABELS sim
  ARGS run --scenario paper-case3 --disturbance csv:${D}/no_such_file.csv RC 2 STDERR "cannot open")
# 0.3 Hz at 100 Hz is N = 333.33: run with the interpolated period read (issue 12); below 2
# samples a fractional period is refused, and so is a non-numeric or unknown Q filter.
servo_cli_test(cli.run_accepts_sine_with_fractional_period LABELS sim
  ARGS run --reference sine:20:0.3 --periods 3 RC 0 STDOUT "\"N\": 333\\.333333")
servo_cli_test(cli.run_refuses_fractional_period_below_two LABELS sim
  ARGS run --N 1.5 RC 2 STDERR "at least 2 samples")
servo_cli_test(cli.run_refuses_unknown_q_filter LABELS sim
  ARGS run --q-filter fir7 RC 2 STDERR "is not off, fir3, fir5, fir9 or fir13")
servo_cli_test(cli.run_reports_the_q_filter LABELS sim
  ARGS run --q-filter fir5 --periods 3 RC 0 STDOUT "\"q_filter\": \"fir5\"")
servo_cli_test(cli.run_refuses_unstable_gains_before_running LABELS sim
  ARGS run --rho 1.5 RC 2 STDERR "rho_range")
# A purely periodic disturbance file (d = 0): SMRC drives |s| to float32 rounding of y, whose
# ulp at |y| <= 20 mm is 1.9e-6, so the steady max stays below 1e-5 (exponent e-06..e-09);
# the SMC keeps |s| at the step-to-step change of 2 sin(2 pi k/400), 2 * 2 pi/400 = 0.031.
# (The experiment's gains: with eps/delta > 2 - rho, e.g. case 3's, the law has a period-2
# cycle at |s| = eps/(2 - rho) - delta even without disturbance; see README.)
servo_cli_test(cli.run_smrc_rejects_periodic_disturbance_file_to_rounding LABELS sim
  ARGS run --law smrc --rho 0.8 --eps 0.005 --delta 0.01 --reference sine:20:0.25
       --disturbance csv:${D}/periodic_400.csv --periods 6 RC 0
  STDOUT "\"steady_max_abs_s\": [0-9.]+e-0[6-9]")
servo_cli_test(cli.run_smc_keeps_step_to_step_change_of_periodic_disturbance LABELS sim
  ARGS run --law smc --rho 0.8 --eps 0.005 --delta 0.01 --reference sine:20:0.25
       --disturbance csv:${D}/periodic_400.csv --periods 6 RC 0
  STDOUT "\"steady_max_abs_s\": 0.0[34]")
servo_cli_test(cli.run_writes_trace_columns LABELS sim
  ARGS run --scenario paper-positioning --csv ${B}/positioning.csv RC 0
  STDOUT "\"scenario\": \"paper-positioning\""
  CSV ${B}/positioning.csv CSV_HEADER "^k,t_s,r_mm,y_mm,e_mm,s,u")

# Issue 12's "Done when": with the Q filter off and whole periods, the paper's reproduction, the
# pmslm experiments and the replayed drive session are bit-identical to the code before it (the
# hashes were recorded from a66f01e; the drive's row at issue 19, see the list). A changed digit
# anywhere in a trace fails it.
add_test(NAME sim.traces_bit_identical_before_the_q_filter
  COMMAND ${CMAKE_COMMAND} -DSERVO_SIM=$<TARGET_FILE:servo_sim>
          -DLIST=${CMAKE_CURRENT_SOURCE_DIR}/data/traces_before_issue12.sha256
          -DSESSION=${PROJECT_SOURCE_DIR}/tests/app/data/session.log
          -DOUT=${CMAKE_CURRENT_BINARY_DIR}/traces_issue12
          -P ${CMAKE_CURRENT_SOURCE_DIR}/traces_unchanged.cmake)
set_tests_properties(sim.traces_bit_identical_before_the_q_filter PROPERTIES LABELS sim TIMEOUT 300)
