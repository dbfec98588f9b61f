# SPDX-License-Identifier: MIT
# The pmslm axis, identification and the section 5.2 experiments with their targets (label sim).
servo_add_gtest(test_pmslm SOURCES test_pmslm.cpp DEPENDS sim_plant LABELS sim)
servo_add_gtest(test_identify SOURCES test_identify.cpp DEPENDS sim_tools LABELS sim)
servo_add_gtest(test_ident_order SOURCES test_ident_order.cpp DEPENDS sim_tools LABELS sim)
servo_add_gtest(test_excite SOURCES test_excite.cpp DEPENDS sim_tools servo_app LABELS sim)
servo_add_gtest(test_experiments SOURCES test_experiments.cpp DEPENDS sim_tools LABELS sim)

# servo_sim identify / run --model from the command line: exit status and the reason.
set(DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)

servo_cli_test(sim.identify_pmslm_prints_the_fit LABELS sim RC 0
  ARGS identify --plant pmslm --order 2,2
  STDOUT "\"na\": 2, \"nb\": 2, \"a\": \\[-0\\.8[5-9][0-9]*, -0\\.1[0-5][0-9]*\\], \"b\": \\[0\\.[45][0-9]*, 0\\.[12][0-9]*\\].*\"r2_increment\"")
# --order nrmse: every ARX(na, nb) up to (4, 4) validated on the last 30 %; on the default axis
# ARX(2,4) validates best (NRMSE 0.0061; ARX(2,3) 0.0066, ARX(2,2) 0.036).
servo_cli_test(sim.identify_pmslm_validates_every_order LABELS sim RC 0
  ARGS identify --plant pmslm --order nrmse
  STDOUT "\"order\": \"nrmse\", \"na\": 2, \"nb\": 4, .*\"zeros\": \\[\\[.*\"validation_nrmse\": 0\\.00[0-9]*, \"candidates\": \\[{\"na\": 1, \"nb\": 1, \"nrmse\": [0-9.e-]+}, .*{\"na\": 4, \"nb\": 4, \"nrmse\": [0-9.e-]+}\\], \"nrmse_choice\": \\[2, 4\\]")
# --order auto (the default): then the design step on each (sim/ident_order.h): ARX(2,4) and
# ARX(2,3) are clean and within 3 x, ARX(2,3) is the simpler; nb = 1 has no sampling zero, the
# designs of ARX(3,4) and ARX(4,4) widen the cancel radius.
servo_cli_test(sim.identify_pmslm_chooses_the_order LABELS sim RC 0
  ARGS identify --plant pmslm
  STDOUT "\"order\": \"auto\", \"na\": 2, \"nb\": 3, .*{\"na\": 2, \"nb\": 1, \"nrmse\": [0-9.e-]+, \"design\": \"no-zero\"}.*{\"na\": 2, \"nb\": 4, \"nrmse\": [0-9.e-]+, \"design\": \"clean\"}.*{\"na\": 4, \"nb\": 4, \"nrmse\": [0-9.e-]+, \"design\": \"widened\"}\\], \"nrmse_choice\": \\[2, 4\\], \"clean_candidates\": 10")
servo_cli_test(sim.identify_refuses_a_bad_order LABELS sim RC 2
  ARGS identify --plant pmslm --order 5,2
  STDERR "--order: '5,2' is not auto, nrmse or NA,NB with NA, NB in 1\\.\\.4")
servo_cli_test(sim.identified_model_file_runs LABELS sim RC 0
  PRE identify --plant pmslm --order 2,2 --out {TMP}/pmslm.model
  ARGS run --scenario pmslm-tracking-smrc --periods 3 --model {TMP}/pmslm.model
  STDOUT "\"model\": \\[-0\\.8")
servo_cli_test(sim.identify_from_a_run_trace LABELS sim RC 0
  PRE run --scenario pmslm-tracking-smc --periods 2 --csv {TMP}/trace.csv
  ARGS identify --csv {TMP}/trace.csv
  STDOUT "\"source\": \"csv:")
servo_cli_test(sim.bad_model_file_refused LABELS sim RC 2
  ARGS run --scenario pmslm-tracking-smrc --model ${DATA}/bad_model.txt
  STDERR "bad_model\\.txt:3: value of 'a2' is not a finite number")
servo_cli_test(sim.missing_model_file_refused LABELS sim RC 2
  ARGS run --model ${DATA}/no_such.model
  STDERR "no_such\\.model: cannot open")
servo_cli_test(sim.bad_csv_refused LABELS sim RC 2
  ARGS identify --csv ${DATA}/bad_log.csv
  STDERR "bad_log\\.csv:4: 2 fields, the header has 3")
servo_cli_test(sim.compare_runs_every_controller LABELS sim RC 0
  ARGS run --scenario pmslm-tracking-smc --periods 3 --compare smc,smrc,smc-exp,pid
  STDOUT "\"compare\": \\[{\"controller\": \"smc\".*\"controller\": \"smrc\".*\"controller\": \"smc-exp\".*\"delta\": 0,.*\"controller\": \"pid\", \"run\": {[^}]*\"law\": \"pid\"")
servo_cli_test(sim.compare_refuses_unknown_controller LABELS sim RC 2
  ARGS run --scenario pmslm-tracking-smc --compare smc,lqr
  STDERR "'lqr' is not")

# servo_sim drive --model: the identified model reaches the firmware over its own protocol,
# SET_PARAM of a1, a2, b1, b2 (indices 10..13) each answered by REPLY cmd 0x0A reason 0.
servo_cli_test(sim.drive_takes_the_identified_model_over_can LABELS sim RC 0
  PRE identify --plant pmslm --order 2,2 --out {TMP}/pmslm.model
  ARGS drive --plant pmslm --model {TMP}/pmslm.model --log ${PROJECT_SOURCE_DIR}/tests/app/data/session.log
  STDOUT "031#0A000A0000000000\n.*031#0A000B0000000000\n.*031#0A000C0000000000\n.*031#0A000D0000000000\n")
servo_cli_test(sim.drive_refuses_a_model_of_another_order LABELS sim RC 2
  PRE identify --plant pmslm --order 3,3 --out {TMP}/pmslm33.model
  ARGS drive --plant pmslm --model {TMP}/pmslm33.model --log ${PROJECT_SOURCE_DIR}/tests/app/data/session.log
  STDERR "pmslm33\\.model is ARX\\(3,3\\); the drive takes ARX\\(2,2\\)")
servo_cli_test(sim.drive_refuses_a_bad_model_file LABELS sim RC 2
  ARGS drive --model ${DATA}/bad_model.txt --log ${PROJECT_SOURCE_DIR}/tests/app/data/session.log
  STDERR "bad_model\\.txt:3: value of 'a2' is not a finite number")

# --axis NAME=VALUE sets one constant of the pmslm axis; a bad name or value is refused, status 2.
servo_cli_test(sim.axis_constant_runs_the_changed_axis LABELS sim RC 0
  ARGS run --scenario pmslm-tracking-smc --periods 3 --axis cogging_n=0 --axis enc_noise_counts=0.3
  STDOUT "\"plant\": \"pmslm\"")
servo_cli_test(sim.axis_refuses_an_unknown_constant LABELS sim RC 2
  ARGS run --scenario pmslm-tracking-smc --axis cogging=1
  STDERR "--axis: 'cogging' is not a constant of the pmslm axis \\(mass_kg")
servo_cli_test(sim.axis_refuses_an_inadmissible_set LABELS sim RC 2
  ARGS identify --plant pmslm --axis latency_s=0.02
  STDERR "latency_s=0.02 refused: latency must be shorter than the control period")
servo_add_gtest(test_qfilter SOURCES test_qfilter.cpp DEPENDS sim_tools LABELS sim)
# The PID baseline's tuning rule (sim/pid_tune.h) on identified axes, re-checked with pid_step.
servo_add_gtest(test_pid_tune SOURCES test_pid_tune.cpp DEPENDS sim_tools LABELS sim)

# servo_sim design (issue 17): the design step on an identified model. The default axis's
# ARX(2,2) fit keeps law (18) (zero -0.40, inside SMRC_PP_ARX_RADIUS 0.5); the 6 kg carriage's ARX(2,2) zero
# (-1.06) is kept by smrc_pp with a Q filter (max |H| >= 1 without one); a zero at z = 1 is
# refused with reason 23 and exit 1; the 6 kg run with the identified model tracks.
servo_cli_test(sim.design_keeps_law18_on_the_default_axis LABELS sim RC 0
  PRE identify --plant pmslm --order 2,2 --out {TMP}/d.model
  ARGS design --model {TMP}/d.model
  STDOUT "\"law\": \"18\", ")
servo_cli_test(sim.design_keeps_an_outside_zero LABELS sim RC 0
  PRE identify --plant pmslm --axis mass_kg=6 --order 2,2 --out {TMP}/m6.model
  ARGS design --model {TMP}/m6.model
  STDOUT "\"law\": \"pp\", .*\"zeros_re\": \\[-1\\.0[0-9]*\\], .*\"zeros_cancelled\": 0, .*\"q_filter\": \"fir")
servo_cli_test(sim.design_refuses_an_uncontrollable_model LABELS sim RC 1
  ARGS design --model ${CMAKE_CURRENT_SOURCE_DIR}/data/uncontrollable.model
  STDOUT "\"refused\": \"uncontrollable\", \"reason_code\": 23")
servo_cli_test(sim.run_keeps_the_zero_of_a_heavier_carriage LABELS sim RC 0
  PRE identify --plant pmslm --axis mass_kg=6 --out {TMP}/m6a.model
  ARGS run --scenario pmslm-tracking-smrc --axis mass_kg=6 --model {TMP}/m6a.model --reference sine:50:0.25 --periods 5
  STDOUT "\"form\": \"pp\"")

# Commissioning (issue 18): the fit of a closed-loop capture, its checks and the parameter set.
servo_add_gtest(test_commission_fit SOURCES test_commission_fit.cpp DEPENDS sim_tools LABELS sim)
# The drive's parameter file (issue 18): round trip, refusals by line, the SET_PARAM order, the run.
servo_add_gtest(test_params_file SOURCES test_params_file.cpp DEPENDS sim_tools LABELS sim)
# servo_sim run --params / drive --params on files params_file_write wrote (through the program).
servo_add_gtest(test_params_cli SOURCES test_params_cli.cpp DEPENDS sim_tools LABELS sim)
foreach(var_name IN LISTS SERVO_VARIANTS)
  servo_variant_suffix(v)
  target_compile_definitions(test_params_cli${v} PRIVATE
    SERVO_SIM_EXE="$<TARGET_FILE:servo_sim${v}>"
    SERVO_SESSION_LOG="${PROJECT_SOURCE_DIR}/tests/app/data/session.log")
  add_dependencies(test_params_cli${v} servo_sim${v})
endforeach()
# --params FILE from the command line: a bad file is refused with FILE:LINE: reason, status 2; the
# drive takes an ARX(2,3) model's frames (model_nb, index 32, and b3, index 35, answered reason 0),
# which --model refuses.
servo_cli_test(sim.run_params_refuses_a_bad_file LABELS sim RC 2
  ARGS run --scenario pmslm-tracking-smrc --params ${DATA}/bad_params.txt
  STDERR "bad_params\\.txt:4: duplicate 'b3' \\(first set on line 3\\)")
servo_cli_test(sim.drive_params_refuses_a_bad_file LABELS sim RC 2
  ARGS drive --plant pmslm --params ${DATA}/bad_params.txt --log ${PROJECT_SOURCE_DIR}/tests/app/data/session.log
  STDERR "bad_params\\.txt:4: duplicate 'b3' \\(first set on line 3\\)")
servo_cli_test(sim.run_params_refuses_another_rate LABELS sim RC 2
  ARGS run --scenario pmslm-tracking-smrc --params ${DATA}/rate1000.params
  STDERR "rate1000\\.params:2: ctrl_rate_hz = 1000: the simulated plant steps at 100 Hz")
servo_cli_test(sim.run_params_refuses_a_gain_given_twice LABELS sim RC 2
  ARGS run --scenario pmslm-tracking-smrc --rho 0.7 --params ${DATA}/arx23.params
  STDERR "--rho and --params: the parameter file sets the law")
servo_cli_test(sim.drive_refuses_model_and_params LABELS sim RC 2
  PRE identify --plant pmslm --order 2,2 --out {TMP}/p22.model
  ARGS drive --plant pmslm --model {TMP}/p22.model --params ${DATA}/arx23.params --log ${PROJECT_SOURCE_DIR}/tests/app/data/session.log
  STDERR "--model and --params")
servo_cli_test(sim.run_params_runs_an_arx23_model LABELS sim RC 0
  ARGS run --scenario pmslm-tracking-smrc --periods 3 --params ${DATA}/arx23.params
  STDOUT "\"form\": \"pp\", .*\"model\": \\[-1\\.444292, 0\\.44427636, 0\\.50921774, -0\\.089098096, -0\\.074467525\\]")
servo_cli_test(sim.drive_params_takes_an_arx23_model LABELS sim RC 0
  ARGS drive --plant pmslm --params ${DATA}/arx23.params --log ${PROJECT_SOURCE_DIR}/tests/app/data/session.log
  STDOUT "031#0A00200000000000\n.*031#0A00230000000000\n")
