# SPDX-License-Identifier: MIT
# The STM32G474 Nucleo board (NUCLEO-G474RE): the HAL on TIM2 (encoder), DAC1, GPIO, FDCAN1,
# TIM6 (control interrupt), TIM5 (microsecond clock), the IWDG and flash; startup, vector table,
# main(); the linker script. Built with boards/toolchain/arm_gcc.cmake (preset stm32g474), where
# g474_project.cmake adds this folder. The build reports flash/RAM use and the control
# interrupt's worst stack depth (stack_depth.py over -fstack-usage / -fcallgraph-info).
set(G474_SOURCES
  src/board.c
  src/timer.c
  src/encoder.c
  src/drive.c
  src/can.c
  src/nvm.c
  src/startup.c
  src/main.c)
include(${CMAKE_CURRENT_SOURCE_DIR}/../common/board_common.cmake)  # what both ports share
list(APPEND G474_SOURCES ${BOARD_COMMON_SOURCES})
set(G474_LD ${CMAKE_CURRENT_SOURCE_DIR}/stm32g474re.ld)

# The recorder's buffer (issue 18): G4_RECORDER_WORDS of include/board_g474/board.h, for servo_app
# (firmware/app/CMakeLists.txt; this folder is added before firmware/).
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/include/board_g474/board.h _g4_rec REGEX "^#define G4_RECORDER_WORDS [0-9]+")
string(REGEX REPLACE "^#define G4_RECORDER_WORDS ([0-9]+).*" "\\1" _g4_rec "${_g4_rec}")
set(SERVO_RECORDER_WORDS ${_g4_rec} PARENT_SCOPE)
add_executable(servo_g474 ${G474_SOURCES})
set_target_properties(servo_g474 PROPERTIES SUFFIX ".elf" LINK_DEPENDS ${G474_LD})
target_include_directories(servo_g474 PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include ${BOARD_COMMON_INCLUDE})
target_link_libraries(servo_g474 PRIVATE servo_app servo_core servo_hal)
# (ServoTargets, which defines SERVO_STRICT_C_FLAGS, is included after this folder is added.)
target_compile_options(servo_g474 PRIVATE -Wall -Wextra -Wconversion -Wdouble-promotion -Wshadow -Werror)
target_link_options(servo_g474 PRIVATE -nostartfiles -T${G474_LD}
  -Wl,-Map=$<TARGET_FILE_DIR:servo_g474>/servo_g474.map -Wl,--print-memory-usage)

set(G474_CI_DIR ${CMAKE_BINARY_DIR}) # the call graphs stack_depth.py reads: every object's
if(G474_LTRANS_DIR)
  set(G474_CI_DIR ${G474_LTRANS_DIR}) # or the link's partitions'
  # The last link's partitions only (a link with fewer would leave stale call graphs behind).
  add_custom_command(TARGET servo_g474 PRE_LINK
    COMMAND ${CMAKE_COMMAND} -E rm -rf ${G474_LTRANS_DIR}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${G474_LTRANS_DIR}
    VERBATIM)
endif()

# Flash/RAM use and the control interrupt's stack depth, printed after every link and written to
# servo_g474.report (tests/cross/stm32g474.cmake bounds them).
find_package(Python3 COMPONENTS Interpreter REQUIRED)
add_custom_command(TARGET servo_g474 POST_BUILD
  COMMAND ${CMAKE_OBJCOPY} -O binary $<TARGET_FILE:servo_g474> $<TARGET_FILE_DIR:servo_g474>/servo_g474.bin
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/stack_depth.py
          --size ${CMAKE_SIZE} --objdump ${CMAKE_OBJDUMP} --elf $<TARGET_FILE:servo_g474> --root TIM6_DAC_IRQHandler --background main
          --indirect "servo_mode_event=*/servo_mode.c:act_*" --nm ${CMAKE_NM}
          --indirect "block_xfer_command=*/block_xfer.c:block_xfer_rec_open"
          --indirect "block_xfer_poll=*/block_xfer.c:block_xfer_rec_read"
          --indirect "block_xfer_poll=*/servo_bg.c:servo_bg_xfer_send"
          --vector 0x4=Reset_Handler --vector 0x118=TIM6_DAC_IRQHandler --vector 0x8=Default_Handler
          --out $<TARGET_FILE_DIR:servo_g474>/servo_g474.report ${G474_CI_DIR}
  VERBATIM)
