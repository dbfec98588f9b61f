# SPDX-License-Identifier: MIT
# The DBC against a reader this project did not write: dbc_frames (the drive's own codec)
# encodes a frame of every message with known values, check_dbc.py decodes them through
# firmware/app/servo.dbc with Debian's canmatrix (python3-canmatrix) and compares each signal.
# Debian's interpreter on purpose: canmatrix is a Debian package, not in a venv earlier on PATH.
set(SERVO_CANMATRIX_PYTHON /usr/bin/python3 CACHE FILEPATH "Python interpreter that has canmatrix (python3-canmatrix)")

servo_add_program(dbc_frames
  SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/dbc_frames.c
  DEPENDS servo_app
  OPTIONS ${SERVO_STRICT_C_FLAGS})

execute_process(
  COMMAND ${SERVO_CANMATRIX_PYTHON} -c "import canmatrix.formats"
  RESULT_VARIABLE servo_canmatrix_rc
  OUTPUT_QUIET ERROR_QUIET)
if(NOT servo_canmatrix_rc EQUAL 0)
  if(SERVO_REQUIRE_ALL)
    message(FATAL_ERROR "canmatrix not found for ${SERVO_CANMATRIX_PYTHON} (Debian: apt-get install python3-canmatrix)")
  endif()
  message(WARNING "canmatrix not found for ${SERVO_CANMATRIX_PYTHON}: test can.dbc_canmatrix skipped (apt-get install python3-canmatrix)")
  return()
endif()

add_test(NAME can.dbc_canmatrix
  COMMAND ${SERVO_CANMATRIX_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/check_dbc.py
          $<TARGET_FILE:dbc_frames> ${PROJECT_SOURCE_DIR}/firmware/app/servo.dbc)
set_tests_properties(can.dbc_canmatrix PROPERTIES LABELS can TIMEOUT 60)
