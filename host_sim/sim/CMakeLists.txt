# SPDX-License-Identifier: MIT
# sim_tools: the simulation around a plant (disturbance models, references, the closed-loop run
# and its scenarios, ARX identification, the commissioning fit and the drive's parameter file);
# used by servo_sim and the sim, paper and fault tests.
servo_add_library(sim_tools
  SOURCES
    src/disturbance.c
    src/reference.c
    src/sim_run.c
    src/scenario.c
    src/identify.c
    src/ident_order.c
    src/pid_tune.c
    src/commission_fit.c
    src/params_file.c
  INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/include
  DEPENDS sim_plant servo_app servo_core
  LIBS m
  OPTIONS -Wall -Wextra -Wshadow -Werror)
