# SPDX-License-Identifier: MIT
# mps2-an386 PIL images (targets.cmake). The top-level CMakeLists.txt does not add boards/ other
# than boards/host yet: a cross tree gets this board through board.cmake (CMAKE_PROJECT_INCLUDE),
# or through add_subdirectory(boards/qemu-mps2-an386) once the top level has that line.
include(${CMAKE_CURRENT_LIST_DIR}/targets.cmake)
