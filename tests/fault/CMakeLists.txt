# SPDX-License-Identifier: MIT
# The fault-injection campaign (label sim): one ctest per scenario and plant, fault.<scenario>[.<plant>],
# each a filter on one gtest program (and san.fault.* for its sanitized copy). The program links the
# test build of the drive (servo_app_inject) and the host board; fault_isr_access.c compiles the
# control interrupt's own source beside accessors to its static state (see its top comment).
set(FAULT_SCENARIOS
  # ctest suffix                      gtest filter
  encoder_stuck.paper                 Plants/FaultP.EncoderStuck/paper
  encoder_stuck.pmslm                 Plants/FaultP.EncoderStuck/pmslm
  encoder_stuck_no_stall.paper        Plants/FaultP.EncoderStuckWithoutTheStallMonitor/paper
  encoder_stuck_no_stall.pmslm        Plants/FaultP.EncoderStuckWithoutTheStallMonitor/pmslm
  encoder_jump.paper                  Plants/FaultP.EncoderJump/paper
  encoder_jump.pmslm                  Plants/FaultP.EncoderJump/pmslm
  encoder_dropout.paper               Plants/FaultP.EncoderDropout/paper
  encoder_dropout.pmslm               Plants/FaultP.EncoderDropout/pmslm
  encoder_wrap                        FaultPaper.EncoderWrap
  amp_fault_mid_track.paper           Plants/FaultP.AmpFaultMidTrack/paper
  amp_fault_mid_track.pmslm           Plants/FaultP.AmpFaultMidTrack/pmslm
  amp_saturated_clamp.paper           Plants/FaultP.AmpSaturatedClamp/paper
  amp_saturated_clamp.pmslm           Plants/FaultP.AmpSaturatedClamp/pmslm
  amp_saturated_output.paper          Plants/FaultP.AmpSaturatedOutput/paper
  amp_saturated_output.pmslm          Plants/FaultP.AmpSaturatedOutput/pmslm
  host_lost_mid_move.paper            Plants/FaultP.HostLostMidMove/paper
  host_lost_mid_move.pmslm            Plants/FaultP.HostLostMidMove/pmslm
  nan_ring.paper                      Plants/FaultP.NanInEachHistoryRing/paper
  nan_ring.pmslm                      Plants/FaultP.NanInEachHistoryRing/pmslm
  overrun.paper                       Plants/FaultP.Overrun/paper
  overrun.pmslm                       Plants/FaultP.Overrun/pmslm
  param_write_enabled.paper           Plants/FaultP.ParamWriteWhileEnabled/paper
  param_write_enabled.pmslm           Plants/FaultP.ParamWriteWhileEnabled/pmslm
  soft_limits_narrowed_enabled.paper  Plants/FaultP.SoftLimitsNarrowedWhileEnabled/paper
  soft_limits_narrowed_enabled.pmslm  Plants/FaultP.SoftLimitsNarrowedWhileEnabled/pmslm
  enc_vmax_below_move.paper           Plants/FaultP.EncoderLimitBelowMoveSpeed/paper
  enc_vmax_below_move.pmslm           Plants/FaultP.EncoderLimitBelowMoveSpeed/pmslm
  mode_switch_full_speed.paper        Plants/FaultP.ModeSwitchAtFullSpeed/paper
  mode_switch_full_speed.pmslm        Plants/FaultP.ModeSwitchAtFullSpeed/pmslm
  soft_limit.paper                    Plants/FaultP.SoftLimitCrossing/paper
  soft_limit.pmslm                    Plants/FaultP.SoftLimitCrossing/pmslm
  bus_flood.paper                     Plants/FaultP.BusFlood/paper
  bus_flood.pmslm                     Plants/FaultP.BusFlood/pmslm
  bus_off.paper                       Plants/FaultP.BusOff/paper
  bus_off.pmslm                       Plants/FaultP.BusOff/pmslm
  power_loss_save                     FaultPaper.PowerLossDuringSaveAtEveryWord
  boot_corrupt_params                 FaultPaper.PowerOnWithCorruptParameterBlock
)

# Where fault_isr_access.c takes servo_isr.c from: the firmware's own by default. A mutant copy
# elsewhere shows that the campaign fails when a reaction is removed (README, "Fault injection").
set(FAULT_ISR_DIR "${PROJECT_SOURCE_DIR}/firmware/app/src" CACHE PATH
    "folder holding the servo_isr.c the fault campaign compiles (mutation checks only)")

foreach(var_name IN LISTS SERVO_VARIANTS)
  servo_variant_suffix(v)
  set(exe test_fault${v})
  add_executable(${exe} test_fault.cpp fault_isr_access.c)
  target_include_directories(${exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${FAULT_ISR_DIR})
  target_compile_definitions(${exe} PRIVATE SERVO_APP_FAULT_INJECTION)
  # Object first, archives after: servo_isr.c's member of servo_app_inject is never pulled.
  target_link_libraries(${exe} PRIVATE servo_app_inject${v} servo_board_host${v} sim_plant${v}
                                       GTest::gtest GTest::gtest_main)
  set(prefix "")
  if(v STREQUAL "_san")
    target_compile_options(${exe} PRIVATE ${SERVO_SAN_FLAGS})
    target_link_options(${exe} PRIVATE ${SERVO_SAN_FLAGS})
    set(prefix "san.")
  endif()
  set(rest ${FAULT_SCENARIOS})
  list(LENGTH rest len)
  while(len GREATER 1)
    list(POP_FRONT rest name filter)
    add_test(NAME ${prefix}fault.${name} COMMAND ${exe} --gtest_filter=${filter})
    # Every scenario must run: a filter that matches nothing, or a skipped test, fails.
    set_tests_properties(${prefix}fault.${name} PROPERTIES LABELS sim TIMEOUT 60
                         FAIL_REGULAR_EXPRESSION "\\[==========\\] 0 tests from;\\[  SKIPPED \\]")
    list(LENGTH rest len)
  endwhile()
endforeach()

# The safety envelope (issue 16, label sim): the review's reproductions and the seeded random
# sessions on both plants. The long run is the benchmark target envelope_long (tests/bench).
foreach(var_name IN LISTS SERVO_VARIANTS)
  servo_variant_suffix(v)
  set(exe test_envelope${v})
  add_executable(${exe} test_envelope.cpp)
  target_include_directories(${exe} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${exe} PRIVATE servo_app_inject${v} servo_board_host${v} sim_tools${v} GTest::gtest)
  set(prefix "")
  set(sessions 150)
  if(v STREQUAL "_san")
    target_compile_options(${exe} PRIVATE ${SERVO_SAN_FLAGS})
    target_link_options(${exe} PRIVATE ${SERVO_SAN_FLAGS})
    set(prefix "san.")
    set(sessions 20)
  endif()
  foreach(plant paper pmslm)
    add_test(NAME ${prefix}envelope.review_defects.${plant}
             COMMAND ${exe} --gtest_filter=Plants/EnvelopeP.*Refused*/${plant}:Plants/EnvelopeP.LeavingTheApproach*/${plant})
    add_test(NAME ${prefix}envelope.stall_quiet.${plant}
             COMMAND ${exe} --gtest_filter=Plants/EnvelopeP.StallMonitorIsQuiet*/${plant})
    add_test(NAME ${prefix}envelope.random_sessions.${plant}
             COMMAND ${exe} --gtest_filter=Plants/EnvelopeP.RandomSessions*/${plant} --sessions ${sessions})
    set_tests_properties(${prefix}envelope.review_defects.${plant} ${prefix}envelope.random_sessions.${plant}
                         ${prefix}envelope.stall_quiet.${plant}
                         PROPERTIES LABELS sim TIMEOUT 300
                         FAIL_REGULAR_EXPRESSION "\\[==========\\] 0 tests from;\\[  SKIPPED \\]")
  endforeach()
endforeach()
