# SPDX-License-Identifier: MIT
# sim_plant: the plant models (the paper's plant, the pmslm axis, the catalogue by name), portable C
# below boards/ in the dependency order: boards/host links it, and the QEMU image compiles it for
# the Cortex-M4F. A file to include (host_sim/plant/CMakeLists.txt does; so does
# boards/qemu-mps2-an386/targets.cmake in its cross tree, where it runs deferred and cannot add a folder).
# Depends on the firmware core only (servo/fmath.h); double is fine here (soft double on the M4F,
# the same IEEE-754 results as the host's SSE2).
servo_add_library(sim_plant
  SOURCES
    ${CMAKE_CURRENT_LIST_DIR}/src/plant_paper.c
    ${CMAKE_CURRENT_LIST_DIR}/src/plant_pmslm.c
    ${CMAKE_CURRENT_LIST_DIR}/src/plants.c
  INCLUDES ${CMAKE_CURRENT_LIST_DIR}/include
  DEPENDS servo_core
  LIBS m
  OPTIONS -Wall -Wextra -Wshadow -Werror)
