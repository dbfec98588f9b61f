# SPDX-License-Identifier: MIT
# servoctl, the PC's tool for the drive on SocketCAN: a core testable in-process against the host
# board (argument parsing, scripts, commands over an abstract transport) and the program on a socket.
# The core uses only the firmware's codec, parameter table and fault names (no HAL function), in
# files by concern: args.c (numbers, each verb's arguments, options, scripts), bus.c (the session's
# I/O), commands.c (the verb table {name, args, help, parse, exec} and each command), servoctl.c
# (servoctl_main), upload.c (the block upload's client), drive_io.c (quiet requests: a
# parameter, the status, the recorder), scope.c and commission.c (issue 18: the recorder to CSV/PNG; the
# axis identified, designed, verified and saved, with the fit of host_sim/sim's commission_fit); servoctl_internal.h is what they share.
servo_add_library(servoctl_core
  SOURCES servoctl.c args.c bus.c commands.c upload.c drive_io.c commission.c scope.c
  INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}
  DEPENDS servo_app servo_hal sim_tools
  LIBS m
  OPTIONS -Wall -Wextra -Wshadow -Werror)

servo_add_program(servoctl
  SOURCES main.c
  DEPENDS servoctl_core servo_socketcan servo_app servo_hal
  OPTIONS -Wall -Wextra -Wshadow -Werror)
