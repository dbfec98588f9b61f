# SPDX-License-Identifier: MIT
# The portable core: float32, static allocation, no OS, no heap, no stdio; C28x-safe.
set(SERVO_CORE_SOURCES
  src/servo_err.c
  src/fmath.c
  src/reaching_law.c
  src/smc_bounds.c
  src/delay_line.c
  src/smrc.c
  src/smrc_arx.c
)
servo_add_library(servo_core
  SOURCES ${SERVO_CORE_SOURCES}
  INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/include
  LIBS m
  OPTIONS ${SERVO_STRICT_C_FLAGS})
