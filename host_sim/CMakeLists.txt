# SPDX-License-Identifier: MIT
# Host simulation: plant and disturbance models, scenarios, the servo_sim program.
servo_add_library(servo_host
  SOURCES
    src/plant_paper.c
    src/plant_pmslm.c
    src/identify.c
    src/plants.c
    src/disturbance.c
    src/reference.c
    src/sim_run.c
    src/scenario.c
  INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/include
  DEPENDS servo_core
  LIBS m
  OPTIONS -Wall -Wextra -Wshadow -Werror)

servo_add_program(servo_sim
  SOURCES
    src/servo_sim/main.c
    src/servo_sim/cli.c
    src/servo_sim/cmd_bounds.c
    src/servo_sim/cmd_run.c
    src/servo_sim/cmd_report.c
    src/servo_sim/cmd_identify.c
  DEPENDS servo_host
  OPTIONS -Wall -Wextra -Wshadow -Werror)

# The sim workflow's build step: reproduce the paper's tables.
add_custom_target(paper_tables
  COMMAND servo_sim report
  DEPENDS servo_sim
  COMMENT "Reproducing the paper's tables (servo_sim report)"
  USES_TERMINAL)
