# SPDX-License-Identifier: MIT
# The STM32G474 Nucleo port (boards/stm32g474-nucleo), included by tests/cross/CMakeLists.txt.
# cross.hal_complete_stm32g474_nucleo comes from the loop over boards/ above.
set(G474_BOARD ${PROJECT_SOURCE_DIR}/boards/stm32g474-nucleo)

# The image, built with the preset's settings, and its bounds:
#  - flash <= 504 KiB: the STM32G474RE's 512 KiB less the 8 KiB kept for the parameter NVM
#    (0x0807E000..0x0807FFFF, stm32g474re.ld);
#  - RAM <= 128 KiB: SRAM1 80 + SRAM2 16 + CCM SRAM 32 (its alias at 0x20018000), all of it;
#  - control-interrupt stack <= 512 bytes: measured 392 (288 of frames along the worst path, the
#    act_track transition, + the 104-byte FP exception frame) plus 30 %: a new local array or
#    a deeper call on the interrupt's path fails the test and has to be looked at.
if(ARM_GCC AND Python3_Interpreter_FOUND)
  add_test(NAME cross.stm32g474_build
    COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DBIN=${CMAKE_CURRENT_BINARY_DIR}/stm32g474
            -DFLASH_MAX=516096 -DRAM_MAX=131072 -DISR_STACK_MAX=512
            -P ${G474_BOARD}/g474_build_check.cmake)
  set_tests_properties(cross.stm32g474_build PROPERTIES LABELS "cross" TIMEOUT 600)
endif()

add_test(NAME cross.stm32g474_board_rules
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_board_rules.py ${G474_BOARD}/src ${G474_BOARD}/include
          ${BOARDS_COMMON})
set_tests_properties(cross.stm32g474_board_rules PROPERTIES LABELS "cross")

# The stack-depth script itself: a fixture call graph with a known worst path, one with
# recursion and one with an unresolved indirect call (both must fail).
set(fx ${CMAKE_CURRENT_BINARY_DIR}/g474_stack_fixtures)
file(WRITE ${fx}/ok/a.c.ci [[graph: { title: "a.c"
node: { title: "isr" label: "isr\na.c:1:6\n16 bytes (static)" }
node: { title: "a.c:leaf" label: "leaf\na.c:2:13\n40 bytes (static)" }
node: { title: "mid" label: "mid\na.c:3:6\n8 bytes (static)" }
edge: { sourcename: "isr" targetname: "mid" label: "a.c:1:20" }
edge: { sourcename: "isr" targetname: "a.c:leaf" label: "a.c:1:30" }
edge: { sourcename: "mid" targetname: "__indirect_call" label: "a.c:3:20" }
node: { title: "a.c:act_big" label: "act_big\na.c:4:13\n64 bytes (static)" }
node: { title: "a.c:act_small" label: "act_small\na.c:5:13\n4 bytes (static)" }
}
]])
file(WRITE ${fx}/rec/r.c.ci [[graph: { title: "r.c"
node: { title: "isr" label: "isr\nr.c:1:6\n16 bytes (static)" }
node: { title: "f" label: "f\nr.c:2:6\n8 bytes (static)" }
edge: { sourcename: "isr" targetname: "f" label: "r.c:1:20" }
edge: { sourcename: "f" targetname: "f" label: "r.c:2:20" }
}
]])
add_test(NAME cross.stm32g474_stack_depth_worst_path
  COMMAND ${Python3_EXECUTABLE} ${G474_BOARD}/stack_depth.py --root isr --frame 0
          --indirect "mid=a.c:act_*" ${fx}/ok)
# isr 16 + mid 8 + act_big 64 = 88 (the other branch, leaf, is 16 + 40 = 56)
set_tests_properties(cross.stm32g474_stack_depth_worst_path PROPERTIES LABELS "cross"
  PASS_REGULAR_EXPRESSION "isr_stack_bytes=88\nisr_path=isr > mid > \\(indirect\\) > a.c:act_big\nfunctions=5\nproblems=0\n")
# The same graph as the link writes it under -flto: two partitions (titles "PART.ltransN.o:name",
# an edge across them by the plain name), the caller's copy mid.constprop.0 holding the indirect
# call (--indirect mid= names it), the actions matched as file:name from their labels, and the
# root given by its plain name though only its copy isr.isra.0 is defined.
file(WRITE ${fx}/lto/ltrans0.ltrans.ci [[graph: { title: "/tmp/cc1.ltrans0.o"
node: { title: "/tmp/cc1.ltrans0.o:isr.isra.0" label: "isr\nsrc/a.c:1:6\n16 bytes (static)" }
node: { title: "/tmp/cc1.ltrans0.o:leaf.lto_priv.0" label: "leaf\nsrc/a.c:2:13\n40 bytes (static)" }
node: { title: "mid.constprop.0" label: "mid.constprop.0\nsrc/a.c:3:6" }
edge: { sourcename: "/tmp/cc1.ltrans0.o:isr.isra.0" targetname: "mid.constprop.0" label: "src/a.c:1:20" }
edge: { sourcename: "/tmp/cc1.ltrans0.o:isr.isra.0" targetname: "/tmp/cc1.ltrans0.o:leaf.lto_priv.0" label: "src/a.c:1:30" }
}
]])
file(WRITE ${fx}/lto/ltrans1.ltrans.ci [[graph: { title: "/tmp/cc1.ltrans1.o"
node: { title: "/tmp/cc1.ltrans1.o:mid.constprop.0" label: "mid\nsrc/a.c:3:6\n8 bytes (static)" }
edge: { sourcename: "/tmp/cc1.ltrans1.o:mid.constprop.0" targetname: "__indirect_call" label: "src/a.c:3:20" }
node: { title: "/tmp/cc1.ltrans1.o:act_big.lto_priv.0" label: "act_big\nsrc/a.c:4:13\n64 bytes (static)" }
node: { title: "/tmp/cc1.ltrans1.o:act_small" label: "act_small\nsrc/a.c:5:13\n4 bytes (static)" }
}
]])
add_test(NAME cross.stm32g474_stack_depth_reads_link_partitions
  COMMAND ${Python3_EXECUTABLE} ${G474_BOARD}/stack_depth.py --root isr --frame 0
          --indirect "mid=*/a.c:act_*" ${fx}/lto)
set_tests_properties(cross.stm32g474_stack_depth_reads_link_partitions PROPERTIES LABELS "cross"
  PASS_REGULAR_EXPRESSION "isr_stack_bytes=88\nisr_path=isr.isra.0 > mid.constprop.0 > \\(indirect\\) > act_big.lto_priv.0\nfunctions=5\nproblems=0\n")
add_test(NAME cross.stm32g474_stack_depth_rejects_indirect
  COMMAND ${Python3_EXECUTABLE} ${G474_BOARD}/stack_depth.py --root isr ${fx}/ok)
set_tests_properties(cross.stm32g474_stack_depth_rejects_indirect PROPERTIES LABELS "cross" WILL_FAIL TRUE)
add_test(NAME cross.stm32g474_stack_depth_rejects_recursion
  COMMAND ${Python3_EXECUTABLE} ${G474_BOARD}/stack_depth.py --root isr ${fx}/rec)
set_tests_properties(cross.stm32g474_stack_depth_rejects_recursion PROPERTIES LABELS "cross" WILL_FAIL TRUE)

# The port's logic on the host: its sources with G4_HOST_REGS (registers in arrays of words),
# checked against the field values of RM0440 (clock tree, pins, TIM2/TIM5/TIM6, DAC, IWDG,
# FDCAN bit timing, filter element and Tx/Rx elements, NVM pages), servo_isr stubbed by the test.
set(G474_HOST_SOURCES board timer encoder drive can nvm)
list(TRANSFORM G474_HOST_SOURCES PREPEND ${G474_BOARD}/src/)
list(TRANSFORM G474_HOST_SOURCES APPEND .c)
list(APPEND G474_HOST_SOURCES ${BOARD_COMMON_SOURCES})
add_executable(test_g474_port_host ${G474_BOARD}/host_test/test_g474_port_host.c ${G474_HOST_SOURCES})
target_include_directories(test_g474_port_host PRIVATE ${G474_BOARD}/include ${BOARDS_COMMON}/include
  ${PROJECT_SOURCE_DIR}/firmware/include ${PROJECT_SOURCE_DIR}/firmware/app/include)
target_link_libraries(test_g474_port_host PRIVATE servo_hal m)
target_compile_definitions(test_g474_port_host PRIVATE G4_HOST_REGS)
target_compile_options(test_g474_port_host PRIVATE ${SERVO_STRICT_C_FLAGS})
add_test(NAME cross.stm32g474_port_on_host_registers COMMAND test_g474_port_host)
set_tests_properties(cross.stm32g474_port_on_host_registers PROPERTIES LABELS "cross")
