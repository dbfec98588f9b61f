# SPDX-License-Identifier: MIT
# Portability of firmware/ and hal/: the rules checker (and proof that it catches each rule),
# a 16-bit-int compile (C28x proxy), and a Cortex-M4F cross build with the strict warnings.
find_package(Python3 COMPONENTS Interpreter)
if(NOT Python3_Interpreter_FOUND)
  if(SERVO_REQUIRE_ALL)
    message(FATAL_ERROR "python3 not found: the portability checker cannot run")
  endif()
  message(WARNING "python3 not found: portability checks skipped")
  return()
endif()
set(CHECKER ${PROJECT_SOURCE_DIR}/cmake/check_portable.py)
set(PORTABLE_DIRS ${PROJECT_SOURCE_DIR}/firmware ${PROJECT_SOURCE_DIR}/hal)

add_test(NAME cross.portable_rules COMMAND ${Python3_EXECUTABLE} ${CHECKER} ${PORTABLE_DIRS})
set_tests_properties(cross.portable_rules PROPERTIES LABELS "cross;unit")

# The checker must fail on each kind of violation, and pass comments and strings.
file(GLOB bad_fixtures ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/bad_*.c)
foreach(f IN LISTS bad_fixtures)
  get_filename_component(stem ${f} NAME_WE)
  add_test(NAME cross.checker_rejects_${stem} COMMAND ${Python3_EXECUTABLE} ${CHECKER} ${f})
  set_tests_properties(cross.checker_rejects_${stem} PROPERTIES LABELS "cross;unit" WILL_FAIL TRUE)
endforeach()
add_test(NAME cross.checker_ignores_comments_and_strings
         COMMAND ${Python3_EXECUTABLE} ${CHECKER} ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/ok_comment.c)
set_tests_properties(cross.checker_ignores_comments_and_strings PROPERTIES LABELS "cross;unit")

# 16-bit int: clang's MSP430 target has sizeof(int) == 2 as C28x does, so -Wconversion there
# flags every int-width assumption in the core. newlib's generic headers serve as the libc.
find_program(CLANG_EXE NAMES clang clang-14)
find_path(NEWLIB_INCLUDE stdint.h PATHS /usr/lib/arm-none-eabi/include NO_DEFAULT_PATH)
file(GLOB_RECURSE portable_sources ${PROJECT_SOURCE_DIR}/firmware/*.c)
if(CLANG_EXE AND NEWLIB_INCLUDE)
  set(i 0)
  add_test(NAME cross.int16_strict_compile
    COMMAND ${CMAKE_COMMAND} -DCLANG=${CLANG_EXE} -DNEWLIB=${NEWLIB_INCLUDE}
            -DINCLUDES=${PROJECT_SOURCE_DIR}/firmware/include$<SEMICOLON>${PROJECT_SOURCE_DIR}/firmware/app/include$<SEMICOLON>${PROJECT_SOURCE_DIR}/hal/include
            -DSOURCES=${PROJECT_SOURCE_DIR}/firmware
            -P ${CMAKE_CURRENT_SOURCE_DIR}/int16_compile.cmake)
  set_tests_properties(cross.int16_strict_compile PROPERTIES LABELS "cross")
elseif(SERVO_REQUIRE_ALL)
  message(FATAL_ERROR "clang or newlib headers missing: the 16-bit-int compile cannot run "
                      "(apt-get install clang-14 libnewlib-arm-none-eabi)")
else()
  message(WARNING "clang or newlib headers missing: 16-bit-int compile skipped")
endif()

# Cortex-M4F: configure and build firmware/ with the arm toolchain file in a tree of its own.
find_program(ARM_GCC arm-none-eabi-gcc)
if(ARM_GCC)
  add_test(NAME cross.cortex_m4f_build
    COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DBIN=${CMAKE_CURRENT_BINARY_DIR}/m4f
            -DTOOLCHAIN=${PROJECT_SOURCE_DIR}/boards/toolchain/arm_gcc.cmake
            -P ${CMAKE_CURRENT_SOURCE_DIR}/cross_build.cmake)
  set_tests_properties(cross.cortex_m4f_build PROPERTIES LABELS "cross" TIMEOUT 600)
elseif(SERVO_REQUIRE_ALL)
  message(FATAL_ERROR "arm-none-eabi-gcc missing (apt-get install gcc-arm-none-eabi libnewlib-arm-none-eabi)")
else()
  message(WARNING "arm-none-eabi-gcc missing: Cortex-M4F build skipped")
endif()

# Static analysis of the core and the drive application: cppcheck's warning, portability and performance checks must be
# clean (a first step towards the MISRA checks; its misra addon needs the rules text).
find_program(CPPCHECK_EXE cppcheck)
if(CPPCHECK_EXE)
  add_test(NAME cross.cppcheck_core
    COMMAND ${CPPCHECK_EXE} --quiet --error-exitcode=1 --enable=warning,portability,performance
            --std=c11 --inline-suppr -I ${PROJECT_SOURCE_DIR}/firmware/include
            -I ${PROJECT_SOURCE_DIR}/firmware/app/include -I ${PROJECT_SOURCE_DIR}/hal/include
            ${PROJECT_SOURCE_DIR}/firmware/src ${PROJECT_SOURCE_DIR}/firmware/app/src)
  set_tests_properties(cross.cppcheck_core PROPERTIES LABELS "cross")
elseif(SERVO_REQUIRE_ALL)
  message(FATAL_ERROR "cppcheck missing (apt-get install cppcheck)")
else()
  message(WARNING "cppcheck missing: static analysis skipped")
endif()

# ---- The TMS320F28379D port (boards/tms320f28379d-launchpad): what can be checked without TI's
# tools. HAL completeness over every board, the port's register offsets against the manual's
# list, the firmware rules on the board's sources, the port compiled with TI's keywords shimmed,
# the configure without cl2000, and the CAN codec / NVM block with one octet per 16-bit unit.
# boards/common holds what the board ports share (CAN bit timing, frame queue, NVM image, DAC code,
# timer period): not a board, compiled into each port that uses it and checked with the board rules
# of each; check_hal_complete.py --common counts a shared module for a board that includes its header
# (boards/common's nvm_image.c defines hal_nvm_* for the ports). boards/template is a board: the
# loop checks it, and the template block at the end compiles, links and runs it.
set(F28_BOARD ${PROJECT_SOURCE_DIR}/boards/tms320f28379d-launchpad)
set(BOARDS_COMMON ${PROJECT_SOURCE_DIR}/boards/common)
include(${BOARDS_COMMON}/board_common.cmake)  # BOARD_COMMON_SOURCES
file(GLOB board_dirs LIST_DIRECTORIES true ${PROJECT_SOURCE_DIR}/boards/*)
foreach(b IN LISTS board_dirs)
  get_filename_component(bname ${b} NAME)
  if(IS_DIRECTORY ${b} AND NOT bname STREQUAL "toolchain" AND NOT bname STREQUAL "common")
    string(REPLACE "-" "_" tname ${bname})
    add_test(NAME cross.hal_complete_${tname}
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_hal_complete.py
              ${PROJECT_SOURCE_DIR}/hal/include ${b} --common ${BOARDS_COMMON})
    set_tests_properties(cross.hal_complete_${tname} PROPERTIES LABELS "cross")
  endif()
endforeach()
add_test(NAME cross.hal_complete_rejects_incomplete_board
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_hal_complete.py
          ${PROJECT_SOURCE_DIR}/hal/include ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/hal_incomplete)
set_tests_properties(cross.hal_complete_rejects_incomplete_board PROPERTIES LABELS "cross" WILL_FAIL TRUE)
add_test(NAME cross.hal_complete_names_the_missing_function
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_hal_complete.py
          ${PROJECT_SOURCE_DIR}/hal/include ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/hal_incomplete
          --common ${BOARDS_COMMON} --expect-missing hal_timer_stop)
set_tests_properties(cross.hal_complete_names_the_missing_function PROPERTIES LABELS "cross")
# --common: a board that includes board_common/nvm_image.h gets hal_nvm_* from boards/common, so
# its own hal_nvm_read is a second definition (without --common the same board misses two).
add_test(NAME cross.hal_complete_counts_boards_common
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_hal_complete.py
          ${PROJECT_SOURCE_DIR}/hal/include ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/hal_common_twice --common ${BOARDS_COMMON})
set_tests_properties(cross.hal_complete_counts_boards_common PROPERTIES LABELS "cross"
  PASS_REGULAR_EXPRESSION "hal_nvm_read defined more than once: [^\n]*board_nvm_twice.c, [^\n]*boards/common/src/nvm_image.c")

add_test(NAME cross.c2000_register_offsets
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_reg_offsets.py
          ${F28_BOARD}/include/board_f28379d/f28379d_regs.h ${CMAKE_CURRENT_SOURCE_DIR}/data/f28379d_offsets.txt)
set_tests_properties(cross.c2000_register_offsets PROPERTIES LABELS "cross")
add_test(NAME cross.c2000_offsets_reject_typo
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_reg_offsets.py
          ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/regs_typo.h ${CMAKE_CURRENT_SOURCE_DIR}/data/f28379d_offsets.txt --partial)
set_tests_properties(cross.c2000_offsets_reject_typo PROPERTIES LABELS "cross" WILL_FAIL TRUE)

add_test(NAME cross.c2000_board_rules
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_board_rules.py ${F28_BOARD} ${BOARDS_COMMON})
set_tests_properties(cross.c2000_board_rules PROPERTIES LABELS "cross")

if(CLANG_EXE AND NEWLIB_INCLUDE)
  add_test(NAME cross.c2000_port_compile
    COMMAND ${CMAKE_COMMAND} -DCLANG=${CLANG_EXE} -DCC=${CMAKE_C_COMPILER} -DNEWLIB=${NEWLIB_INCLUDE}
            -DINCLUDES=${F28_BOARD}/include$<SEMICOLON>${BOARDS_COMMON}/include$<SEMICOLON>${PROJECT_SOURCE_DIR}/firmware/include$<SEMICOLON>${PROJECT_SOURCE_DIR}/firmware/app/include$<SEMICOLON>${PROJECT_SOURCE_DIR}/hal/include
            -DSOURCES=${F28_BOARD}/src$<SEMICOLON>${BOARDS_COMMON}/src -DOBJ=${CMAKE_CURRENT_BINARY_DIR}/c2000_obj
            -P ${CMAKE_CURRENT_SOURCE_DIR}/c2000_port_compile.cmake)
  set_tests_properties(cross.c2000_port_compile PROPERTIES LABELS "cross")
endif()

add_test(NAME cross.c2000_configure_without_cgt
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DBIN=${CMAKE_CURRENT_BINARY_DIR}/c2000_nocgt
          -P ${CMAKE_CURRENT_SOURCE_DIR}/c2000_configure_check.cmake)
set_tests_properties(cross.c2000_configure_without_cgt PROPERTIES LABELS "cross" TIMEOUT 120)

add_executable(test_octet_units test_octet_units.c)
target_link_libraries(test_octet_units PRIVATE servo_app servo_core)
target_compile_options(test_octet_units PRIVATE ${SERVO_STRICT_C_FLAGS})
add_test(NAME cross.octet_units_codec_nvm COMMAND test_octet_units)
set_tests_properties(cross.octet_units_codec_nvm PROPERTIES LABELS "cross")
if(CLANG_EXE AND NEWLIB_INCLUDE)
  add_test(NAME cross.c2000_port_compile_rejects_narrowing
    COMMAND ${CMAKE_COMMAND} -DCLANG=${CLANG_EXE} -DCC=${CMAKE_C_COMPILER} -DNEWLIB=${NEWLIB_INCLUDE}
            -DINCLUDES=${F28_BOARD}/include -DSOURCES=${CMAKE_CURRENT_SOURCE_DIR}/fixtures/c2000_bad
            -DOBJ=${CMAKE_CURRENT_BINARY_DIR}/c2000_bad_obj -P ${CMAKE_CURRENT_SOURCE_DIR}/c2000_port_compile.cmake)
  set_tests_properties(cross.c2000_port_compile_rejects_narrowing PROPERTIES LABELS "cross" WILL_FAIL TRUE)
endif()

# The whole drive linked against the port (arm-none-eabi stands in for the TI linker): no
# undefined symbol. The same link with the fixture board (no hal_timer_stop, no main) must fail.
if(ARM_GCC)
  add_test(NAME cross.c2000_port_link
    COMMAND ${CMAKE_COMMAND} -DARM_GCC=${ARM_GCC}
            -DINCLUDES=${F28_BOARD}/include$<SEMICOLON>${BOARDS_COMMON}/include$<SEMICOLON>${PROJECT_SOURCE_DIR}/firmware/include$<SEMICOLON>${PROJECT_SOURCE_DIR}/firmware/app/include$<SEMICOLON>${PROJECT_SOURCE_DIR}/hal/include
            -DDIRS=${PROJECT_SOURCE_DIR}/firmware$<SEMICOLON>${F28_BOARD}/src$<SEMICOLON>${BOARDS_COMMON}/src
            -DOUT=${CMAKE_CURRENT_BINARY_DIR}/c2000_link.elf -P ${CMAKE_CURRENT_SOURCE_DIR}/c2000_port_link.cmake)
  set_tests_properties(cross.c2000_port_link PROPERTIES LABELS "cross" TIMEOUT 300)
  add_test(NAME cross.c2000_port_link_rejects_incomplete_board
    COMMAND ${CMAKE_COMMAND} -DARM_GCC=${ARM_GCC}
            -DINCLUDES=${PROJECT_SOURCE_DIR}/firmware/include$<SEMICOLON>${PROJECT_SOURCE_DIR}/firmware/app/include$<SEMICOLON>${PROJECT_SOURCE_DIR}/hal/include
            -DDIRS=${PROJECT_SOURCE_DIR}/firmware$<SEMICOLON>${CMAKE_CURRENT_SOURCE_DIR}/fixtures/hal_incomplete
            -DOUT=${CMAKE_CURRENT_BINARY_DIR}/c2000_link_bad.elf -P ${CMAKE_CURRENT_SOURCE_DIR}/c2000_port_link.cmake)
  set_tests_properties(cross.c2000_port_link_rejects_incomplete_board PROPERTIES LABELS "cross" WILL_FAIL TRUE TIMEOUT 300)
endif()

# The port's logic on the host: its sources with F28_HOST_REGS (registers in an array, DCAN A's
# message objects modelled: f28_host_regs.h), checked against the field values of the manual;
# the firmware's parameter block saved on its NVM. Then the whole drive on the same port (the
# real servo_isr: the first test stubs it), for what the firmware does to the receive objects.
set(F28_HOST_SOURCES board gpio timer encoder drive can nvm)
list(TRANSFORM F28_HOST_SOURCES PREPEND ${F28_BOARD}/src/)
list(TRANSFORM F28_HOST_SOURCES APPEND .c)
list(APPEND F28_HOST_SOURCES ${BOARD_COMMON_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/f28_host_regs.c)
foreach(t test_c2000_port_host test_c2000_firmware_host)
  add_executable(${t} ${t}.c ${F28_HOST_SOURCES})
  target_include_directories(${t} PRIVATE ${F28_BOARD}/include ${BOARDS_COMMON}/include ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${t} PRIVATE F28_HOST_REGS)
  target_compile_options(${t} PRIVATE ${SERVO_STRICT_C_FLAGS} -fno-strict-aliasing)
  target_link_libraries(${t} PRIVATE servo_app servo_core)
  target_link_options(${t} PRIVATE -Wl,--defsym=RamfuncsLoadEnd=RamfuncsLoadStart)
endforeach()
add_test(NAME cross.c2000_port_on_host_registers COMMAND test_c2000_port_host)
set_tests_properties(cross.c2000_port_on_host_registers PROPERTIES LABELS "cross")
add_test(NAME cross.c2000_firmware_on_host_registers COMMAND test_c2000_firmware_host)
set_tests_properties(cross.c2000_firmware_on_host_registers PROPERTIES LABELS "cross")

# The CAN bit timing both ports take their register value from (boards/common), on its own.
add_executable(test_can_bit_timing test_can_bit_timing.c ${BOARDS_COMMON}/src/can_bit_timing.c)
target_include_directories(test_can_bit_timing PRIVATE ${BOARDS_COMMON}/include)
target_compile_options(test_can_bit_timing PRIVATE ${SERVO_STRICT_C_FLAGS})
add_test(NAME cross.can_bit_timing COMMAND test_can_bit_timing)
set_tests_properties(cross.can_bit_timing PROPERTIES LABELS "cross;unit")

# The board template (boards/template): what a new port copies, kept correct by building it.
set(TEMPLATE_BOARD ${PROJECT_SOURCE_DIR}/boards/template)
add_test(NAME cross.template_board_rules
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_board_rules.py ${TEMPLATE_BOARD})
set_tests_properties(cross.template_board_rules PROPERTIES LABELS "cross")
set(TEMPLATE_INCLUDES ${TEMPLATE_BOARD}/include$<SEMICOLON>${BOARDS_COMMON}/include$<SEMICOLON>${PROJECT_SOURCE_DIR}/firmware/include$<SEMICOLON>${PROJECT_SOURCE_DIR}/firmware/app/include$<SEMICOLON>${PROJECT_SOURCE_DIR}/hal/include)
if(CLANG_EXE AND NEWLIB_INCLUDE)
  add_test(NAME cross.template_compile
    COMMAND ${CMAKE_COMMAND} -DCLANG=${CLANG_EXE} -DCC=${CMAKE_C_COMPILER} -DNEWLIB=${NEWLIB_INCLUDE}
            -DINCLUDES=${TEMPLATE_INCLUDES} -DSOURCES=${TEMPLATE_BOARD}/src$<SEMICOLON>${BOARDS_COMMON}/src
            -DOBJ=${CMAKE_CURRENT_BINARY_DIR}/template_obj -P ${CMAKE_CURRENT_SOURCE_DIR}/c2000_port_compile.cmake)
  set_tests_properties(cross.template_compile PROPERTIES LABELS "cross")
endif()
if(ARM_GCC)
  add_test(NAME cross.template_link
    COMMAND ${CMAKE_COMMAND} -DARM_GCC=${ARM_GCC} -DINCLUDES=${TEMPLATE_INCLUDES}
            -DDIRS=${PROJECT_SOURCE_DIR}/firmware$<SEMICOLON>${TEMPLATE_BOARD}/src$<SEMICOLON>${BOARDS_COMMON}/src
            -DOUT=${CMAKE_CURRENT_BINARY_DIR}/template_link.elf -P ${CMAKE_CURRENT_SOURCE_DIR}/c2000_port_link.cmake)
  set_tests_properties(cross.template_link PROPERTIES LABELS "cross" TIMEOUT 300)
endif()
file(GLOB template_sources ${TEMPLATE_BOARD}/src/*.c)
list(FILTER template_sources EXCLUDE REGEX "/main\\.c$")
add_executable(test_template_host test_template_host.c ${template_sources} ${BOARD_COMMON_SOURCES})
target_include_directories(test_template_host PRIVATE ${TEMPLATE_BOARD}/include ${BOARDS_COMMON}/include)
target_compile_options(test_template_host PRIVATE ${SERVO_STRICT_C_FLAGS})
target_link_libraries(test_template_host PRIVATE servo_app servo_core m)
add_test(NAME cross.template_on_host COMMAND test_template_host)
set_tests_properties(cross.template_on_host PROPERTIES LABELS "cross")

# Further checks, one file each (the STM32G474 port's build, MISRA C:2012, clang-tidy).
# A part missing from the tree is a configure error, never a silently smaller suite.
foreach(part stm32g474 misra tidy)
  include(${CMAKE_CURRENT_SOURCE_DIR}/${part}.cmake)
endforeach()

# ---- Issue 19: no soft double and no 64-bit division on the control interrupt's path. The call
# graph of servo_isr in the STM32G474 image (cross.stm32g474_build's tree) and in the mps2-an386
# PIL image (tests/pil: cross.isr_callgraph_mps2_an386) is walked over objdump's disassembly
# (check_isr_callgraph.py); any __aeabi_d* / __*df* / __aeabi_f2lz / __aeabi_l2f /
# __aeabi_ldivmod / __udivmoddi4 ... helper reachable from it fails. The fixtures prove the check
# can fail: a servo_isr calling each kind of helper through a callee must be caught, by name.
find_program(ARM_OBJDUMP arm-none-eabi-objdump)
if(ARM_GCC AND ARM_OBJDUMP)
  set(ISR_CALLGRAPH ${CMAKE_CURRENT_SOURCE_DIR}/check_isr_callgraph.py)
  set_tests_properties(cross.stm32g474_build PROPERTIES FIXTURES_SETUP g474_image)
  add_test(NAME cross.isr_callgraph_stm32g474
    COMMAND ${Python3_EXECUTABLE} ${ISR_CALLGRAPH} --objdump ${ARM_OBJDUMP}
            --elf ${CMAKE_CURRENT_BINARY_DIR}/stm32g474/boards/stm32g474-nucleo/servo_g474.elf
            --root servo_isr --indirect "servo_mode_event=act_*")
  set_tests_properties(cross.isr_callgraph_stm32g474 PROPERTIES LABELS "cross" FIXTURES_REQUIRED g474_image)
  foreach(fx "1;f2lz;__aeabi_f2lz" "2;ldivmod;__aeabi_ldivmod" "3;double;__aeabi_dmul")
    list(GET fx 0 kind)
    list(GET fx 1 tag)
    list(GET fx 2 helper)
    add_test(NAME cross.isr_callgraph_rejects_${tag}
      COMMAND ${CMAKE_COMMAND} -DARM_GCC=${ARM_GCC} -DOBJDUMP=${ARM_OBJDUMP} -DPYTHON=${Python3_EXECUTABLE}
              -DCHECK=${ISR_CALLGRAPH} -DSRC=${CMAKE_CURRENT_SOURCE_DIR}/fixtures/isr_callgraph/bad_isr.c
              -DKIND=${kind} -DHELPER=${helper} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/isr_callgraph/bad_${tag}.elf
              -P ${CMAKE_CURRENT_SOURCE_DIR}/isr_callgraph_fixture.cmake)
    set_tests_properties(cross.isr_callgraph_rejects_${tag} PROPERTIES LABELS "cross"
                         PASS_REGULAR_EXPRESSION "banned: ${helper} \\([^)]*\\) via servo_isr > isr_callee > ${helper}")
  endforeach()
elseif(SERVO_REQUIRE_ALL)
  message(FATAL_ERROR "arm-none-eabi-gcc / objdump missing: the interrupt's call-graph check cannot run")
endif()
