# SPDX-License-Identifier: MIT
# The hardware abstraction: headers only. Each executable links exactly one implementation
# (a board, boards/host, or the recording fake of tests/app): link-time substitution.
add_library(servo_hal INTERFACE)
target_include_directories(servo_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
# servo_add_library links DEPENDS as <name><suffix>: the sanitized variants get the same headers.
add_library(servo_hal_san INTERFACE)
target_include_directories(servo_hal_san INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
