# SPDX-License-Identifier: MIT
# The TMS320F28379D LaunchPad board: the HAL on eQEP1, DAC A, GPIO, DCAN A, CPU Timer 0 + PIE,
# the watchdog, flash; main(); the linker command file. Built only with TI's cl2000
# (boards/toolchain/ti-c2000.cmake, preset c2000), where c2000_project.cmake adds this folder.
# Without TI's tools the same sources are compiled by clang with TI's keywords shimmed
# (tests/cross: cross.c2000_port_compile).
set(F28379D_SOURCES
  src/board.c
  src/gpio.c
  src/timer.c
  src/encoder.c
  src/drive.c
  src/can.c
  src/nvm.c
  src/nvm_f021.c
  src/startup.c
  src/main.c)
include(${CMAKE_CURRENT_SOURCE_DIR}/../common/board_common.cmake)  # what both ports share
list(APPEND F28379D_SOURCES ${BOARD_COMMON_SOURCES})
option(SERVO_F021_API "Program the NVM sectors with TI's F021 flash API (C2000Ware)" OFF)
set(C2000WARE_ROOT "" CACHE PATH "C2000Ware root (for the F021 flash API, SERVO_F021_API=ON)")

# The recorder's buffer (issue 18): F28_RECORDER_WORDS of include/board_f28379d/board.h, for
# servo_app (firmware/app/CMakeLists.txt; this folder is added before firmware/).
file(STRINGS ${CMAKE_CURRENT_SOURCE_DIR}/include/board_f28379d/board.h _f28_rec REGEX "^#define F28_RECORDER_WORDS [0-9]+")
string(REGEX REPLACE "^#define F28_RECORDER_WORDS ([0-9]+).*" "\\1" _f28_rec "${_f28_rec}")
set(SERVO_RECORDER_WORDS ${_f28_rec} PARENT_SCOPE)
add_executable(servo_f28379d ${F28379D_SOURCES})
set_target_properties(servo_f28379d PROPERTIES SUFFIX ".out")
target_include_directories(servo_f28379d PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include ${BOARD_COMMON_INCLUDE})
target_link_libraries(servo_f28379d PRIVATE servo_app servo_core servo_hal)
target_compile_definitions(servo_f28379d PRIVATE CPU1)
target_link_options(servo_f28379d PRIVATE
  --rom_model --reread_libs --warn_sections
  --search_path=${C2000_CGT_ROOT}/lib --library=libc.a
  ${CMAKE_CURRENT_SOURCE_DIR}/f28379d_flash.cmd)
if(SERVO_F021_API)
  target_compile_definitions(servo_f28379d PRIVATE SERVO_F021_API)
  target_include_directories(servo_f28379d PRIVATE ${C2000WARE_ROOT}/libraries/flash_api/f2837xd/include)
  target_link_options(servo_f28379d PRIVATE
    --library=${C2000WARE_ROOT}/libraries/flash_api/f2837xd/lib/F021_API_F2837xD_FPU32.lib)
endif()
# History capacity: the default SERVO_N_MAX = 10000. The firmware's .bss is about 124 kB with it
# and the 16 kB recorder on Cortex-M4 (the STM32G474's build), about 62 K words on C28x: it fits
# GS0..GS15 (64 K words), about 2 K left (docs/boards/f28379d.md).
