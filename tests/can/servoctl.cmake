# SPDX-License-Identifier: MIT
# servoctl: its core end to end in-process against the real firmware on the host board (every
# command, scripts, the exit statuses), and the built program's command line (no kernel CAN needed).
servo_add_gtest(test_can_servoctl
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_servoctl.cpp
  DEPENDS servoctl_core servo_app servo_board_host sim_plant
  LABELS can)
foreach(var_name IN LISTS SERVO_VARIANTS)
  servo_variant_suffix(v)
  # Each variant runs its own servoctl (the sanitized test the sanitized program).
  target_compile_definitions(test_can_servoctl${v} PRIVATE SERVOCTL_EXE="$<TARGET_FILE:servoctl${v}>")
  add_dependencies(test_can_servoctl${v} servoctl${v})
endforeach()
