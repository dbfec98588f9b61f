# SPDX-License-Identifier: MIT
# servoctl commission and scope (issue 18): end to end in-process against the firmware on the host
# board and the paper's plant (no kernel CAN needed); the bad inputs the issue names.
servo_add_gtest(test_can_commission
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_commission.cpp
  DEPENDS servoctl_core servo_app servo_board_host sim_plant
  LABELS can)
