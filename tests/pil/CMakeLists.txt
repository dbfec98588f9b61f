# SPDX-License-Identifier: MIT
# Processor in the loop (label pil): the drive firmware cross-compiled for Cortex-M4F, run on
# QEMU's mps2-an386 with the plant in the image (boards/qemu-mps2-an386), against the same
# session on the host; and exact instruction counts from QEMU's execution log.
find_program(QEMU_SYSTEM_ARM qemu-system-arm)
find_program(PIL_ARM_GCC arm-none-eabi-gcc)
find_program(PIL_ARM_NM arm-none-eabi-nm)
find_package(Python3 COMPONENTS Interpreter)
if(NOT QEMU_SYSTEM_ARM OR NOT PIL_ARM_GCC OR NOT PIL_ARM_NM OR NOT Python3_Interpreter_FOUND)
  if(SERVO_REQUIRE_ALL)
    message(FATAL_ERROR "qemu-system-arm, arm-none-eabi-gcc or python3 missing: the PIL suite cannot run "
                        "(apt-get install qemu-system-arm gcc-arm-none-eabi libnewlib-arm-none-eabi python3)")
  endif()
  message(WARNING "qemu-system-arm, arm-none-eabi-gcc or python3 missing: PIL suite skipped "
                  "(apt-get install qemu-system-arm gcc-arm-none-eabi libnewlib-arm-none-eabi python3)")
  return()
endif()

set(PIL_BOARD ${PROJECT_SOURCE_DIR}/boards/qemu-mps2-an386)

# The host side of the comparison: the same session, script and plant code on boards/host.
add_executable(pil_host pil_host.c ${PIL_BOARD}/src/pil_script.c)
target_include_directories(pil_host PRIVATE ${PIL_BOARD}/include)
target_link_libraries(pil_host PRIVATE servo_app servo_board_host sim_plant servo_core)
target_compile_options(pil_host PRIVATE ${SERVO_STRICT_C_FLAGS})

add_executable(pil_count pil_count.c)
target_compile_options(pil_count PRIVATE -Wall -Wextra -Werror)

# The images, in a cross tree of the suite's own (as cross.cortex_m4f_build does); the other
# pil tests need it (fixture).
set(PIL_M4 ${CMAKE_CURRENT_BINARY_DIR}/m4)
add_test(NAME pil.build_images
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DBIN=${PIL_M4}
          -DTOOLCHAIN=${PROJECT_SOURCE_DIR}/boards/toolchain/arm_gcc.cmake
          -DHOOK=${PIL_BOARD}/board.cmake -P ${CMAKE_CURRENT_SOURCE_DIR}/pil_build.cmake)
set_tests_properties(pil.build_images PROPERTIES LABELS "pil" TIMEOUT 900 FIXTURES_SETUP pil_images)

# QEMU's command line: the brief's, plus -icount (virtual time = instructions executed, idle
# skipped) so the control interrupt lands at the same instruction on every run whatever the
# host's load: the tick is 10 ms = 10^7 instructions, the background always finishes first.
set(PIL_QEMU ${QEMU_SYSTEM_ARM} -M mps2-an386 -semihosting-config enable=on,target=native
             -icount shift=0,sleep=off)
# paper_pp: the paper plant on the smrc_pp form (the any-axis law, law_form 2 derived at boot).
foreach(plant paper pmslm paper_pp)
  add_test(NAME pil.session_${plant}
    COMMAND ${CMAKE_COMMAND} "-DQEMU=${PIL_QEMU}" -DIMAGE=${PIL_M4}/pil_${plant}.elf
            -DHOST=$<TARGET_FILE:pil_host> -DPLANT=${plant} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/${plant}
            -P ${CMAKE_CURRENT_SOURCE_DIR}/pil_session.cmake)
  set_tests_properties(pil.session_${plant} PROPERTIES LABELS "pil" TIMEOUT 600 FIXTURES_REQUIRED pil_images)
endforeach()

# The comparison is not vacuous: the paper image against the host's pmslm session must fail.
add_test(NAME pil.session_rejects_other_plant
  COMMAND ${CMAKE_COMMAND} "-DQEMU=${PIL_QEMU}" -DIMAGE=${PIL_M4}/pil_paper.elf
          -DHOST=$<TARGET_FILE:pil_host> -DPLANT=pmslm -DOUT=${CMAKE_CURRENT_BINARY_DIR}/mismatch
          -P ${CMAKE_CURRENT_SOURCE_DIR}/pil_session.cmake)
set_tests_properties(pil.session_rejects_other_plant PROPERTIES LABELS "pil" TIMEOUT 600
                     PASS_REGULAR_EXPRESSION "pmslm: first difference at line"
                     FIXTURES_REQUIRED pil_images)

# Exact instruction counts (paper plant: the cheapest plant step, so the log stays short).
string(REPLACE ";" " " PIL_QEMU_LINE "${PIL_QEMU}")
add_test(NAME pil.instruction_counts
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/pil_counts.py --qemu "${PIL_QEMU_LINE}"
          --image ${PIL_M4}/pil_paper.elf --nm ${PIL_ARM_NM} --count $<TARGET_FILE:pil_count>
          --expected ${CMAKE_CURRENT_SOURCE_DIR}/counts.txt --out ${CMAKE_CURRENT_BINARY_DIR}/counts)
set_tests_properties(pil.instruction_counts PROPERTIES LABELS "pil" TIMEOUT 900 FIXTURES_REQUIRED pil_images)
# The same session with the capture recorder running every tick (issue 19: "the recorder
# running"), against its own stored counts and waive lines.
add_test(NAME pil.instruction_counts_capture
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/pil_counts.py --qemu "${PIL_QEMU_LINE}"
          --image ${PIL_M4}/pil_paper_capture.elf --nm ${PIL_ARM_NM} --count $<TARGET_FILE:pil_count>
          --expected ${CMAKE_CURRENT_SOURCE_DIR}/counts_capture.txt --out ${CMAKE_CURRENT_BINARY_DIR}/counts_capture)
set_tests_properties(pil.instruction_counts_capture PROPERTIES LABELS "pil" TIMEOUT 900 FIXTURES_REQUIRED pil_images)
# The same with a trigger the session meets on a moving tick (the trigger's tick; the triggered
# capture's count-down on every tick after it), against its own stored counts.
add_test(NAME pil.instruction_counts_capture_trig
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/pil_counts.py --qemu "${PIL_QEMU_LINE}"
          --image ${PIL_M4}/pil_paper_capture_trig.elf --nm ${PIL_ARM_NM} --count $<TARGET_FILE:pil_count>
          --expected ${CMAKE_CURRENT_SOURCE_DIR}/counts_capture_trig.txt --out ${CMAKE_CURRENT_BINARY_DIR}/counts_capture_trig)
set_tests_properties(pil.instruction_counts_capture_trig PROPERTIES LABELS "pil" TIMEOUT 900 FIXTURES_REQUIRED pil_images)
# The same session on the smrc_pp form (issue 19: "with the any-axis issue's law"; the design
# step's Q filter included), against its own stored counts and waive lines.
add_test(NAME pil.instruction_counts_pp
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/pil_counts.py --qemu "${PIL_QEMU_LINE}"
          --image ${PIL_M4}/pil_paper_pp.elf --nm ${PIL_ARM_NM} --count $<TARGET_FILE:pil_count>
          --expected ${CMAKE_CURRENT_SOURCE_DIR}/counts_pp.txt --out ${CMAKE_CURRENT_BINARY_DIR}/counts_pp)
set_tests_properties(pil.instruction_counts_pp PROPERTIES LABELS "pil" TIMEOUT 900 FIXTURES_REQUIRED pil_images)

# Issue 19: no soft double, no float <-> int64 conversion and no 64-bit division reachable from
# servo_isr in the PIL image (tests/cross/check_isr_callgraph.py; its fixtures and the STM32G474
# image's check are in tests/cross). The plant's enable hook is the one indirect call of the HAL.
find_program(PIL_ARM_OBJDUMP arm-none-eabi-objdump)
if(PIL_ARM_OBJDUMP)
  add_test(NAME cross.isr_callgraph_mps2_an386
    COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tests/cross/check_isr_callgraph.py
            --objdump ${PIL_ARM_OBJDUMP} --elf ${PIL_M4}/pil_paper.elf --root servo_isr
            --indirect "servo_mode_event=act_*" --indirect "hal_drive_enable=paper_enable")
  set_tests_properties(cross.isr_callgraph_mps2_an386 PROPERTIES LABELS "pil;cross" FIXTURES_REQUIRED pil_images)
endif()
