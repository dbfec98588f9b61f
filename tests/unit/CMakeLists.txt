# SPDX-License-Identifier: MIT
# Unit and reference tests of the portable control core (label "unit").
servo_add_gtest(test_bounds SOURCES test_bounds.cpp DEPENDS servo_core LABELS unit)
