# SPDX-License-Identifier: MIT
# Hook for a cross tree while the top-level CMakeLists.txt has no line for this board: pass
# -DCMAKE_PROJECT_INCLUDE=<this file> (the cortex-m4-qemu preset and tests/pil do). It defers
# the board's targets to the end of the top-level file, so they see the same settings (C
# standard, -ffp-contract=off, ServoTargets) as firmware/.
set(QEMU_BOARD_TARGETS ${CMAKE_CURRENT_LIST_DIR}/targets.cmake)
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL include ${QEMU_BOARD_TARGETS})
