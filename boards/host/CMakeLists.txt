# SPDX-License-Identifier: MIT
# The host board: the HAL bound to a simulated plant in simulated time, CAN as in-memory queues.
servo_add_library(servo_board_host
  SOURCES src/host_hal.c
  INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/include
  DEPENDS servo_hal servo_host
  OPTIONS -Wall -Wextra -Wconversion -Wshadow -Werror)
