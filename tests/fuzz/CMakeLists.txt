# SPDX-License-Identifier: MIT
# Coverage-guided fuzzing (label fuzz): libFuzzer targets built by clang-14 directly on the sources
# (-fsanitize=fuzzer,address,undefined), whatever compiler the project itself is configured with.
# ctest runs each target for a short deterministic campaign (fixed seed, the committed corpus) and
# replays its regression inputs; the `fuzz` build target runs the long campaigns (README "Fuzzing").
find_program(SERVO_FUZZ_CC NAMES clang-14 DOC "clang with libFuzzer (Debian: clang-14 libclang-rt-14-dev)")
set(_fuzz_ok FALSE)
if(SERVO_FUZZ_CC)
  # The compiler alone is not enough: libFuzzer's runtime is libclang-rt-14-dev.
  set(_probe_dir ${CMAKE_CURRENT_BINARY_DIR}/probe)
  file(MAKE_DIRECTORY ${_probe_dir})
  file(WRITE ${_probe_dir}/probe.c
    "#include <stddef.h>\n#include <stdint.h>\nint LLVMFuzzerTestOneInput(const uint8_t *d, size_t n) { (void)d; (void)n; return 0; }\n")
  execute_process(
    COMMAND ${SERVO_FUZZ_CC} -fsanitize=fuzzer,address,undefined ${_probe_dir}/probe.c -o ${_probe_dir}/probe
    RESULT_VARIABLE _probe_rc OUTPUT_QUIET ERROR_VARIABLE _probe_err)
  if(_probe_rc EQUAL 0)
    set(_fuzz_ok TRUE)
  endif()
endif()
if(NOT _fuzz_ok)
  set(_why "clang-14 with libFuzzer not found (Debian: apt-get install clang-14 libclang-rt-14-dev)")
  if(SERVO_FUZZ_CC)
    set(_why "${SERVO_FUZZ_CC} cannot link -fsanitize=fuzzer,address,undefined (Debian: apt-get install libclang-rt-14-dev): ${_probe_err}")
  endif()
  if(SERVO_REQUIRE_ALL)
    message(FATAL_ERROR "${_why}")
  endif()
  message(WARNING "${_why}: the fuzz tests are skipped")
  return()
endif()

set(SERVO_FUZZ_LONG_RUNS 10000000 CACHE STRING "inputs per target of the `fuzz` build target's campaigns")

set(_src ${PROJECT_SOURCE_DIR})
file(GLOB _core ${_src}/firmware/src/*.c)
file(GLOB _app ${_src}/firmware/app/src/*.c)
set(_hs ${_src}/host_sim)
set(_host
  ${_hs}/plant/src/plant_paper.c ${_hs}/plant/src/plant_pmslm.c ${_hs}/plant/src/plants.c
  ${_hs}/sim/src/identify.c ${_hs}/sim/src/disturbance.c ${_hs}/sim/src/reference.c
  ${_hs}/sim/src/sim_run.c ${_hs}/sim/src/scenario.c ${_hs}/sim/src/pid_tune.c)
set(_board ${_src}/boards/host/src/host_hal.c)
set(_sim_cli ${_hs}/servo_sim/cli.c ${_hs}/servo_sim/drive_can.c ${_hs}/socketcan/src/socketcan.c
             ${_hs}/sim/src/params_file.c) # cmd_drive.c's --params FILE
file(GLOB_RECURSE _headers ${_src}/firmware/*.h ${_src}/hal/*.h ${_src}/boards/host/*.h ${_hs}/*.h)
list(APPEND _headers ${_hs}/servo_sim/cmd_drive.c) # included by fuzz_candump.c
set(_inc -I${_src}/firmware/include -I${_src}/firmware/app/include -I${_src}/hal/include
         -I${_src}/boards/host/include -I${_hs}/plant/include -I${_hs}/sim/include
         -I${_hs}/socketcan/include
         -I${_hs}/servo_sim) # fuzz_candump.c includes cmd_drive.c
# The hash of the drive's state runs twice per frame: kept out of the coverage feedback (speed).
set(_flags -g -O1 -std=c11 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined
           -fsanitize-coverage-ignorelist=${CMAKE_CURRENT_SOURCE_DIR}/coverage_ignore.txt
           -DSERVO_APP_FAULT_INJECTION)

# servo_fuzz_target(NAME RUNS MAX_LEN SOURCES...): build fuzz_NAME, test fuzz.NAME.
function(servo_fuzz_target name runs max_len)
  set(bin ${CMAKE_CURRENT_BINARY_DIR}/fuzz_${name})
  add_custom_command(OUTPUT ${bin}
    COMMAND ${SERVO_FUZZ_CC} ${_flags} ${_inc} ${ARGN} -lm -o ${bin}
    DEPENDS ${ARGN} ${_headers} ${CMAKE_CURRENT_SOURCE_DIR}/coverage_ignore.txt
    COMMENT "Building fuzz target fuzz_${name} (clang-14, libFuzzer + ASan + UBSan)"
    VERBATIM)
  add_custom_target(fuzz_${name} ALL DEPENDS ${bin})
  set(common -DFUZZER=${bin} -DNAME=${name} -DMAX_LEN=${max_len}
             -DCORPUS=${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}
             -DREGRESS=${CMAKE_CURRENT_SOURCE_DIR}/regress/${name})
  add_test(NAME fuzz.${name}
    COMMAND ${CMAKE_COMMAND} ${common} -DRUNS=${runs} -DWORK=${CMAKE_CURRENT_BINARY_DIR}/work/${name}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.cmake)
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT 300)
  add_custom_target(fuzz_long_${name}
    COMMAND ${CMAKE_COMMAND} ${common} -DRUNS=${SERVO_FUZZ_LONG_RUNS} -DLONG=1
            -DWORK=${CMAKE_CURRENT_BINARY_DIR}/long/${name} -P ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.cmake
    DEPENDS fuzz_${name}
    COMMENT "Fuzzing ${name}: ${SERVO_FUZZ_LONG_RUNS} inputs"
    USES_TERMINAL)
endfunction()

# The drive runs tens of control ticks per frame (~400 inputs/s sanitized on the committed corpus,
# against 30 000-60 000 for the readers): 10 000 inputs keep its ctest near 30 s (100 000 would take
# about 4 minutes); the long campaign runs the full count.
servo_fuzz_target(can_drive 10000 640 ${_core} ${_app} ${_board} ${_host} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_can_drive.c)
servo_fuzz_target(candump 100000 4096 ${_core} ${_app} ${_board} ${_host} ${_sim_cli}
                  ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_candump.c)
servo_fuzz_target(nvm 100000 600 ${_core} ${_src}/firmware/app/src/nvm_block.c ${_src}/firmware/app/src/params.c
                  ${_src}/firmware/app/src/wire.c ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_nvm.c)
servo_fuzz_target(sim_files 100000 4096 ${_core} ${_host} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_sim_files.c)

# The long campaigns, one target after the other (each prints executions, coverage, corpus size).
add_dependencies(fuzz_long_candump fuzz_long_can_drive)
add_dependencies(fuzz_long_nvm fuzz_long_candump)
add_dependencies(fuzz_long_sim_files fuzz_long_nvm)
add_custom_target(fuzz)
add_dependencies(fuzz fuzz_long_sim_files)
