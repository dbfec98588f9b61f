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
  src/smrc_period.c
  src/smrc_pp.c
  src/smrc_pp_design.c
  src/pid.c
)
servo_add_library(servo_core
  SOURCES ${SERVO_CORE_SOURCES}
  INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/include
  LIBS m
  OPTIONS ${SERVO_STRICT_C_FLAGS})

# A build step, not only a test: the build fails on an 8-bit type, double, heap, stdio, or a
# system header beyond the four the core may use, anywhere in firmware/ or hal/.
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_custom_target(portability_check ALL
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/cmake/check_portable.py
            ${PROJECT_SOURCE_DIR}/firmware ${PROJECT_SOURCE_DIR}/hal
    COMMENT "Checking firmware/ and hal/ against the portability rules")
elseif(SERVO_REQUIRE_ALL)
  message(FATAL_ERROR "python3 not found: the portability check cannot run")
endif()

add_subdirectory(app)
