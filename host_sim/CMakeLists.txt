# SPDX-License-Identifier: MIT
# Host simulation, one folder per part (dependencies point down this list):
#   plant/      sim_plant        the plant models (also below boards/: boards/host and the QEMU image link it)
#   sim/        sim_tools        disturbance, references, the closed-loop run, scenarios, identification
#   socketcan/  servo_socketcan  SocketCAN raw sockets (Linux)
#   servo_sim/  servo_sim        the simulation program (declared here, below)
#   servoctl/   servoctl         the PC's tool on SocketCAN (servoctl_core + the program)
#   plots/                       gnuplot scripts for the figures
# The top level adds plant/ before boards/host; the rest is added here.
add_subdirectory(sim)
add_subdirectory(socketcan)

# servo_sim is declared in this file rather than in servo_sim/CMakeLists.txt so the program stays
# at build/<dir>/host_sim/servo_sim, the path the docs give (a subfolder's build directory would
# take that name). drive runs the firmware application on the host board (boards/host), bound to
# a plant; drive --can moves the board's CAN queues to a SocketCAN socket.
servo_add_program(servo_sim
  SOURCES
    servo_sim/main.c
    servo_sim/cli.c
    servo_sim/cmd_bounds.c
    servo_sim/cmd_run.c
    servo_sim/cmd_report.c
    servo_sim/cmd_identify.c
    servo_sim/cmd_drive.c
    servo_sim/cmd_params.c
    servo_sim/cmd_design.c
    servo_sim/cmd_commission.c
    servo_sim/drive_can.c
  DEPENDS sim_tools sim_plant servo_app servo_board_host servo_socketcan servoctl_core
  OPTIONS -Wall -Wextra -Wshadow -Werror)

# servoctl, the PC's tool on SocketCAN (its own folder; a missing folder is a configure error).
add_subdirectory(servoctl)

# The sim workflow's build step: reproduce the paper's tables.
add_custom_target(paper_tables
  COMMAND servo_sim report
  DEPENDS servo_sim
  COMMENT "Reproducing the paper's tables (servo_sim report)"
  USES_TERMINAL)

# The sim workflow's figures: PNGs from the CSV traces with gnuplot (Debian: gnuplot-nox) into
# ${CMAKE_BINARY_DIR}/figures, copied to docs/figures for the README.
find_package(Python3 COMPONENTS Interpreter)
# The Q-filter and fractional-period benchmark (issue 12): tables on stdout and in
# ${CMAKE_BINARY_DIR}/qfilter/qfilter.md; deterministic (fixed noise seeds), about 30 s.
if(Python3_Interpreter_FOUND)
  add_custom_target(qfilter_bench
    COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/plots/qfilter_bench.py
            $<TARGET_FILE:servo_sim> ${CMAKE_BINARY_DIR}/qfilter --periods 12
    DEPENDS servo_sim
    COMMENT "Q filter and fractional-period benchmark (servo_sim run on the pmslm axis)"
    USES_TERMINAL)
endif()
find_program(GNUPLOT_EXECUTABLE gnuplot)
if(GNUPLOT_EXECUTABLE)
  add_custom_target(figures
    COMMAND ${CMAKE_COMMAND} -DSERVO_SIM=$<TARGET_FILE:servo_sim> -DGNUPLOT=${GNUPLOT_EXECUTABLE}
            -DPYTHON=${Python3_EXECUTABLE}
            -DPLOTS=${CMAKE_CURRENT_SOURCE_DIR}/plots -DOUT=${CMAKE_BINARY_DIR}/figures
            -DDOCS=${PROJECT_SOURCE_DIR}/docs/figures -P ${CMAKE_CURRENT_SOURCE_DIR}/plots/make_figures.cmake
    DEPENDS servo_sim
    COMMENT "Plotting the paper's figures (gnuplot) into ${CMAKE_BINARY_DIR}/figures"
    USES_TERMINAL)
elseif(SERVO_REQUIRE_ALL)
  message(FATAL_ERROR "gnuplot not found: the figures need it (Debian: apt-get install gnuplot-nox)")
else()
  message(WARNING "gnuplot not found: the 'figures' target only says so (apt-get install gnuplot-nox)")
  add_custom_target(figures
    COMMAND ${CMAKE_COMMAND} -E echo "figures skipped: gnuplot not found (apt-get install gnuplot-nox)"
    VERBATIM)
endif()
