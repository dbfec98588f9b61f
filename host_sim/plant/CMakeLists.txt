# SPDX-License-Identifier: MIT
# The plant models, library sim_plant (defined in sim_plant.cmake, which the QEMU board's cross tree
# includes too).
include(${CMAKE_CURRENT_LIST_DIR}/sim_plant.cmake)
