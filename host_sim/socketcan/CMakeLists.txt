# SPDX-License-Identifier: MIT
# servo_socketcan: SocketCAN raw sockets for the host programs (servo_sim drive --can, servoctl);
# Linux only. Frames are the HAL's hal_can_frame_t; no other dependency.
servo_add_library(servo_socketcan
  SOURCES src/socketcan.c
  INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/include
  DEPENDS servo_hal
  OPTIONS -Wall -Wextra -Wshadow -Werror)
