# SPDX-License-Identifier: MIT
# The drive application: modes, faults, parameters, CAN protocol. Portable like the core:
# it reaches hardware only through the hal/ headers (link one implementation per executable).
set(SERVO_APP_SOURCES
  src/wire.c
  src/params.c
  src/nvm_block.c
  src/move_profile.c
  src/trk_ref.c
  src/band_monitor.c
  src/dist_meter.c
  src/mailbox.c
  src/recorder.c
  src/block_xfer.c
  src/excite.c
  src/can_codec.c
  src/servo_fault.c
  src/servo_derive.c
  src/servo_link.c
  src/servo_mode.c
  src/servo_isr.c
  src/servo_cfg.c
  src/servo_bg.c
  src/servo.c
)
servo_add_library(servo_app
  SOURCES ${SERVO_APP_SOURCES}
  INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/include
  DEPENDS servo_core servo_hal
  OPTIONS ${SERVO_STRICT_C_FLAGS})

# The recorder's buffer in 32-bit words (recorder.h): a board's CMakeLists sets SERVO_RECORDER_WORDS
# (before this folder is added); PUBLIC, so the board's own sources see the same value.
if(SERVO_RECORDER_WORDS)
  target_compile_definitions(servo_app PUBLIC SERVO_RECORDER_WORDS=${SERVO_RECORDER_WORDS})
endif()

# Test build only: adds servo_inject_nan_once for the NOT_FINITE fault path.
if(NOT CMAKE_CROSSCOMPILING)
  servo_add_library(servo_app_inject
    SOURCES ${SERVO_APP_SOURCES}
    INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/include
    DEPENDS servo_core servo_hal
    OPTIONS ${SERVO_STRICT_C_FLAGS} -DSERVO_APP_FAULT_INJECTION)
endif()
