# SPDX-License-Identifier: MIT
# The drive application (label app) and its CAN protocol (label can).
add_library(app_hal_fake STATIC fake/hal_fake.c)
target_include_directories(app_hal_fake PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(app_hal_fake PUBLIC servo_hal)
if(SERVO_SANITIZERS)
  add_library(app_hal_fake_san STATIC fake/hal_fake.c)
  target_include_directories(app_hal_fake_san PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(app_hal_fake_san PUBLIC servo_hal_san)
  target_compile_options(app_hal_fake_san PUBLIC ${SERVO_SAN_FLAGS})
  target_link_options(app_hal_fake_san PUBLIC ${SERVO_SAN_FLAGS})
endif()

servo_add_gtest(test_app_servo_fake
  SOURCES test_servo_fake.cpp
  DEPENDS servo_app_inject app_hal_fake
  LABELS app)

servo_add_gtest(test_app_modules
  SOURCES test_modules.cpp
  DEPENDS servo_app app_hal_fake
  LABELS app)

servo_add_gtest(test_app_move_profile
  SOURCES test_move_profile.cpp
  DEPENDS servo_app app_hal_fake
  LABELS app)

servo_add_gtest(test_app_trk_ref
  SOURCES test_trk_ref.cpp
  DEPENDS servo_app app_hal_fake
  LABELS app)

servo_add_gtest(test_app_nvm_banks
  SOURCES test_nvm_banks.cpp
  DEPENDS servo_app app_hal_fake
  LABELS app)

servo_add_gtest(test_app_servo_derive
  SOURCES test_servo_derive.cpp
  DEPENDS servo_app app_hal_fake
  LABELS app)

servo_add_gtest(test_app_servo_host
  SOURCES test_servo_host.cpp
  DEPENDS servo_app servo_board_host sim_tools
  LABELS app)

servo_add_gtest(test_app_drive_pp
  SOURCES test_drive_pp.cpp
  DEPENDS servo_app servo_board_host sim_tools
  LABELS app)

servo_add_gtest(test_can_codec
  SOURCES test_can_codec.cpp test_dbc.cpp
  DEPENDS servo_app app_hal_fake
  LABELS can)
foreach(t test_can_codec test_can_codec_san)
  if(TARGET ${t})
    target_compile_definitions(${t} PRIVATE SERVO_DBC_PATH="${PROJECT_SOURCE_DIR}/firmware/app/servo.dbc")
  endif()
endforeach()

# End to end through the servo_sim program (plain and sanitized copies each run their own).
servo_add_gtest(test_app_drive_replay
  SOURCES test_drive_replay.cpp
  DEPENDS servo_app app_hal_fake
  LABELS app)
foreach(var_name IN LISTS SERVO_VARIANTS)
  servo_variant_suffix(v)
  target_compile_definitions(test_app_drive_replay${v} PRIVATE
    SERVO_SIM_EXE="$<TARGET_FILE:servo_sim${v}>"
    SERVO_SESSION_LOG="${CMAKE_CURRENT_SOURCE_DIR}/data/session.log")
  add_dependencies(test_app_drive_replay${v} servo_sim${v})
endforeach()
servo_add_gtest(test_app_mutation_kills
  SOURCES test_mutation_kills.cpp
  DEPENDS servo_app_inject app_hal_fake
  LABELS app)

servo_add_gtest(test_app_recorder
  SOURCES test_recorder.cpp
  DEPENDS servo_app app_hal_fake
  LABELS app)

servo_add_gtest(test_app_bg_link
  SOURCES test_bg_link.cpp
  DEPENDS servo_app app_hal_fake
  LABELS app)

servo_add_gtest(test_app_block_xfer
  SOURCES test_block_xfer.cpp
  DEPENDS servo_app app_hal_fake
  LABELS app)

# servoctl's upload client against block_xfer in process (a lossy fake transport).
servo_add_gtest(test_app_servoctl_upload
  SOURCES test_servoctl_upload.cpp
  DEPENDS servoctl_core servo_app app_hal_fake
  LABELS app)

# Issue 18 wired into the drive: REC_ARM, REC_STOP, CAPTURE_STATUS, EXCITE_CFG, EXCITE and the
# block upload of the capture, through servo_poll and the control interrupt on the fake HAL.
servo_add_gtest(test_app_commission_frames
  SOURCES test_commission_frames.cpp
  DEPENDS servo_app app_hal_fake
  LABELS app)
