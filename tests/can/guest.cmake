# SPDX-License-Identifier: MIT
# can.guest_session: the end-to-end SocketCAN session (servo_sim drive --can, servoctl, can-utils)
# in a guest kernel under QEMU, because this project's machines' kernels have no CAN. The kernel
# is Debian's linux-image-amd64, downloaded at test time (first run only) into
# ${CMAKE_BINARY_DIR}/guest-kernel by tests/can/guest/fetch_kernel.sh. See tests/can/guest/.
set(_guest_dir ${CMAKE_CURRENT_SOURCE_DIR}/guest)
set(_guest_missing "")
foreach(tool qemu-system-x86_64 busybox cpio cansend candump cangen apt-get dpkg-deb xz)
  string(MAKE_C_IDENTIFIER "SERVO_GUEST_${tool}" _var)
  find_program(${_var} ${tool})
  if(NOT ${_var})
    list(APPEND _guest_missing ${tool})
  endif()
endforeach()
if(NOT TARGET servo_sim OR NOT TARGET servoctl OR NOT TARGET test_can_socketcan)
  list(APPEND _guest_missing "the servo_sim, servoctl and test_can_socketcan targets")
endif()

if(_guest_missing)
  string(REPLACE ";" ", " _guest_missing "${_guest_missing}")
  set(_msg "can.guest_session skipped: missing ${_guest_missing} (apt-get install qemu-system-x86 busybox-static cpio can-utils)")
  if(SERVO_REQUIRE_ALL)
    message(FATAL_ERROR "${_msg}")
  else()
    message(WARNING "${_msg}")
  endif()
else()
  add_test(NAME can.guest_session
    COMMAND bash ${_guest_dir}/run_guest.sh
            --work ${CMAKE_CURRENT_BINARY_DIR}/guest
            --kernel-dir ${CMAKE_BINARY_DIR}/guest-kernel
            --servo-sim $<TARGET_FILE:servo_sim>
            --servoctl $<TARGET_FILE:servoctl>
            --socket-tests $<TARGET_FILE:test_can_socketcan>
            --timeout 330)
  # QEMU's emulated CPU is one host thread, its I/O another: the guest's pacing is measured, so
  # nothing else runs beside it under the preset's two jobs.
  set_tests_properties(can.guest_session PROPERTIES LABELS can TIMEOUT 420 PROCESSORS 2)
endif()
