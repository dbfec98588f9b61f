# SPDX-License-Identifier: MIT
# The host board: the HAL bound to a simulated plant in simulated time, CAN as in-memory queues.
servo_add_library(servo_board_host
  SOURCES src/host_hal.c
  INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/include
  DEPENDS servo_hal servo_host
  OPTIONS -Wall -Wextra -Wconversion -Wshadow -Werror)

# `servo_sim drive` (host_sim/src/servo_sim/cmd_drive.c) runs the firmware on this board: it is
# attached to servo_sim here, where servo_app and this board exist (servo_sim is defined earlier).
foreach(var_name IN LISTS SERVO_VARIANTS)
  servo_variant_suffix(v)
  if(TARGET servo_sim${v})
    target_sources(servo_sim${v} PRIVATE ${PROJECT_SOURCE_DIR}/host_sim/src/servo_sim/cmd_drive.c)
    target_link_libraries(servo_sim${v} PRIVATE servo_app${v} servo_board_host${v})
  endif()
endforeach()
