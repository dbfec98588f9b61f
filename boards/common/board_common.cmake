# SPDX-License-Identifier: MIT
# What the board ports share (boards/common): included by each port's CMakeLists.txt and by
# tests/cross. Not a board: no HAL of its own, no target; each port compiles these sources into
# its image with its own flags. BOARD_COMMON_SOURCES lists every module; a port takes all of them
# (a module it does not call costs nothing after --gc-sections) or names the ones it uses.
set(BOARD_COMMON_DIR ${CMAKE_CURRENT_LIST_DIR})
set(BOARD_COMMON_INCLUDE ${BOARD_COMMON_DIR}/include)
set(BOARD_COMMON_SOURCES
  ${BOARD_COMMON_DIR}/src/can_bit_timing.c  # CAN bit timing from the controller's clock and limits
  ${BOARD_COMMON_DIR}/src/frame_queue.c     # the CAN frame FIFO behind hal_can_send / hal_can_receive
  ${BOARD_COMMON_DIR}/src/nvm_image.c       # hal_nvm_* on a RAM image, the flash rewrite a port hook
  ${BOARD_COMMON_DIR}/src/timer_period.c)   # prescaler and period for the control rate
# board_common/dac_code.h (volts to a 12-bit DAC code) is inline: it runs in the control interrupt.
