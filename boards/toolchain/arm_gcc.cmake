# SPDX-License-Identifier: MIT
# GNU Arm Embedded toolchain (arm-none-eabi-gcc + newlib). Pick the core with SERVO_CPU
# (default cortex-m4f); the core's flags come from cpu/<SERVO_CPU>.cmake, as tinyusb splits them.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)
if(NOT SERVO_CPU)
  set(SERVO_CPU cortex-m4f)
endif()
set(SERVO_CPU ${SERVO_CPU} CACHE STRING "target core (boards/toolchain/cpu/<name>.cmake)")

find_program(CMAKE_C_COMPILER arm-none-eabi-gcc REQUIRED)
find_program(CMAKE_CXX_COMPILER arm-none-eabi-g++ REQUIRED)
find_program(CMAKE_ASM_COMPILER arm-none-eabi-gcc REQUIRED)
find_program(CMAKE_SIZE arm-none-eabi-size)
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

include(${CMAKE_CURRENT_LIST_DIR}/cpu/${SERVO_CPU}.cmake)

set(CMAKE_C_FLAGS_INIT "${SERVO_CPU_FLAGS} -ffunction-sections -fdata-sections")
set(CMAKE_CXX_FLAGS_INIT "${SERVO_CPU_FLAGS} -ffunction-sections -fdata-sections")
set(CMAKE_ASM_FLAGS_INIT "${SERVO_CPU_FLAGS}")
# -ffp-contract=off at the link too: the images link with whole-program optimisation
# (CMAKE_INTERPROCEDURAL_OPTIMIZATION, -flto: the cortex-m4-qemu and stm32g474 presets, the PIL
# tree), where the code is generated at the link; the same rule as the compile's (CMakeLists.txt;
# GCC also keeps it per function). Without -flto the link ignores it.
set(CMAKE_EXE_LINKER_FLAGS_INIT "${SERVO_CPU_FLAGS} -ffp-contract=off -Wl,--gc-sections -specs=nano.specs -specs=nosys.specs")

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
