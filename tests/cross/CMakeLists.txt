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
