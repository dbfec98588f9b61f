# SPDX-License-Identifier: MIT
# The host board: the HAL bound to a simulated plant in simulated time, CAN as in-memory queues.
# Below every host program: it links the plant models (host_sim/plant) and nothing above them.
servo_add_library(servo_board_host
  SOURCES src/host_hal.c
  INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/include
  DEPENDS servo_hal sim_plant
  OPTIONS -Wall -Wextra -Wconversion -Wshadow -Werror)
