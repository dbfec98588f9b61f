# SPDX-License-Identifier: MIT
# The pmslm axis, identification and the section 5.2 experiments with their targets (label sim).
servo_add_gtest(test_pmslm SOURCES test_pmslm.cpp DEPENDS servo_host LABELS sim)
servo_add_gtest(test_identify SOURCES test_identify.cpp DEPENDS servo_host LABELS sim)
servo_add_gtest(test_experiments SOURCES test_experiments.cpp DEPENDS servo_host LABELS sim)

# servo_sim identify / run --model from the command line: exit status and the reason.
set(EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/run_expect.cmake)
set(DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)
set(TMP ${CMAKE_CURRENT_BINARY_DIR}/tmp)
function(servo_sim_expect name)
  cmake_parse_arguments(A "" "RC;ERR_RE;OUT_RE" "ARGS;PRE" ${ARGN})
  add_test(NAME sim.${name}
    COMMAND ${CMAKE_COMMAND} "-DEXE=$<TARGET_FILE:servo_sim>" "-DARGS=${A_ARGS}"
            "-DPRE=${A_PRE}" "-DRC=${A_RC}" "-DERR_RE=${A_ERR_RE}" "-DOUT_RE=${A_OUT_RE}"
            "-DTMP=${TMP}/${name}" -P ${EXPECT})
  set_tests_properties(sim.${name} PROPERTIES LABELS sim TIMEOUT 60)
endfunction()

servo_sim_expect(identify_pmslm_prints_the_fit RC 0
  ARGS identify --plant pmslm
  OUT_RE "\"a1\": -0\\.8[5-9][0-9]*, \"a2\": -0\\.1[0-5][0-9]*, \"b1\": 0\\.[45][0-9]*, \"b2\": 0\\.[12][0-9]*.*\"r2_increment\"")
servo_sim_expect(identified_model_file_runs RC 0
  PRE identify --plant pmslm --out {TMP}/pmslm.model
  ARGS run --scenario pmslm-tracking-smrc --periods 3 --model {TMP}/pmslm.model
  OUT_RE "\"model\": \\[-0\\.8")
servo_sim_expect(identify_from_a_run_trace RC 0
  PRE run --scenario pmslm-tracking-smc --periods 2 --csv {TMP}/trace.csv
  ARGS identify --csv {TMP}/trace.csv
  OUT_RE "\"source\": \"csv:")
servo_sim_expect(bad_model_file_refused RC 2
  ARGS run --scenario pmslm-tracking-smrc --model ${DATA}/bad_model.txt
  ERR_RE "bad_model\\.txt:3: value of 'a2' is not a finite number")
servo_sim_expect(missing_model_file_refused RC 2
  ARGS run --model ${DATA}/no_such.model
  ERR_RE "no_such\\.model: cannot open")
servo_sim_expect(bad_csv_refused RC 2
  ARGS identify --csv ${DATA}/bad_log.csv
  ERR_RE "bad_log\\.csv:4: 2 fields, the header has 3")
servo_sim_expect(compare_runs_every_controller RC 0
  ARGS run --scenario pmslm-tracking-smc --periods 3 --compare smc,smrc,smc-exp,pid
  OUT_RE "\"compare\": \\[{\"controller\": \"smc\".*\"controller\": \"smrc\".*\"controller\": \"smc-exp\".*\"delta\": 0,.*\"controller\": \"pid\", \"run\": {[^}]*\"law\": \"pid\"")
servo_sim_expect(compare_refuses_unknown_controller RC 2
  ARGS run --scenario pmslm-tracking-smc --compare smc,lqr
  ERR_RE "'lqr' is not")
