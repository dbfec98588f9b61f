# SPDX-License-Identifier: MIT
# The SocketCAN transport (host_sim/socketcan/src/socketcan.c) and servo_sim drive --can: the pure framing
# always, the socket where the kernel has PF_CAN and vcan0, the command line everywhere.
servo_add_gtest(test_can_socketcan
  SOURCES ${CMAKE_CURRENT_LIST_DIR}/test_socketcan.cpp
  DEPENDS servo_socketcan
  LABELS can)
foreach(var_name IN LISTS SERVO_VARIANTS)
  servo_variant_suffix(v)
  # Each variant runs its own servo_sim (the sanitized test the sanitized program).
  target_compile_definitions(test_can_socketcan${v} PRIVATE SERVO_SIM_EXE="$<TARGET_FILE:servo_sim${v}>")
  add_dependencies(test_can_socketcan${v} servo_sim${v})
endforeach()
