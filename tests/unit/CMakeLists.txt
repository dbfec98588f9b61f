# SPDX-License-Identifier: MIT
# Unit and reference tests of the portable control core (label "unit").
servo_add_gtest(test_bounds SOURCES test_bounds.cpp DEPENDS servo_core LABELS unit)
servo_add_gtest(test_bounds_property SOURCES test_bounds_property.cpp DEPENDS servo_core LABELS unit)
servo_add_gtest(test_delay_line SOURCES test_delay_line.cpp DEPENDS servo_core LABELS unit)
servo_add_gtest(test_reaching_law SOURCES test_reaching_law.cpp DEPENDS servo_core LABELS unit)
servo_add_gtest(test_smrc SOURCES test_smrc.cpp DEPENDS servo_core LABELS unit)
servo_add_gtest(test_smrc_arx SOURCES test_smrc_arx.cpp DEPENDS servo_core LABELS unit)
if(Eigen3_FOUND)
  servo_add_gtest(test_smrc_eigen SOURCES test_smrc_eigen.cpp DEPENDS servo_core LIBS Eigen3::Eigen LABELS unit)
endif()
# Lockstep against the frozen reference of law (18) (smrc_arx_ref.c, the firmware's strict flags).
servo_add_gtest(test_smrc_arx_lockstep SOURCES test_smrc_arx_lockstep.cpp smrc_arx_ref.c
                DEPENDS servo_core LABELS unit)
set_source_files_properties(smrc_arx_ref.c PROPERTIES COMPILE_OPTIONS "${SERVO_STRICT_C_FLAGS}")
servo_add_gtest(test_smrc_period SOURCES test_smrc_period.cpp DEPENDS servo_core LABELS unit)
servo_add_gtest(test_unit_mutation_kills SOURCES test_mutation_kills.cpp DEPENDS servo_core LABELS unit)
servo_add_gtest(test_smrc_pp SOURCES test_smrc_pp.cpp DEPENDS servo_core LABELS unit)
