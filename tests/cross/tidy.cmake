# SPDX-License-Identifier: MIT
# clang-tidy (issue 11, "Static analysis") over firmware/ and hal/: the checks of
# firmware/.clang-tidy (bugprone-*, cert-*, performance-*, readability-function-size, the
# narrowing and float-conversion checks), every one an error. Explicit flags instead of a
# compile database: C11, -ffp-contract=off, -Wfloat-conversion, the build's include directories;
# once as built and once with the test build's SERVO_APP_FAULT_INJECTION. Included by
# tests/cross/CMakeLists.txt (after its python3 check).
find_program(CLANG_TIDY_EXE NAMES clang-tidy-14 clang-tidy)
if(NOT CLANG_TIDY_EXE)
  if(SERVO_REQUIRE_ALL)
    message(FATAL_ERROR "clang-tidy missing: the clang-tidy check cannot run (apt-get install clang-tidy-14)")
  endif()
  message(WARNING "clang-tidy missing: clang-tidy check skipped")
  return()
endif()

set(_tidy_args
  ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tidy_check.py
  --clang-tidy ${CLANG_TIDY_EXE} --config-file ${PROJECT_SOURCE_DIR}/firmware/.clang-tidy
  --root ${PROJECT_SOURCE_DIR} --pending ${CMAKE_CURRENT_SOURCE_DIR}/tidy_pending.txt
  -I ${PROJECT_SOURCE_DIR}/firmware/include -I ${PROJECT_SOURCE_DIR}/firmware/app/include
  -I ${PROJECT_SOURCE_DIR}/hal/include)
add_test(NAME cross.clang_tidy
  COMMAND ${_tidy_args} --config "" --config SERVO_APP_FAULT_INJECTION
          ${PROJECT_SOURCE_DIR}/firmware ${PROJECT_SOURCE_DIR}/hal)
set_tests_properties(cross.clang_tidy PROPERTIES LABELS "cross" TIMEOUT 600)

# The check fails on a float narrowing it must catch (fixture with a double->float and a
# float->int32 implicit conversion) and names the check.
add_test(NAME cross.clang_tidy_rejects_float_narrowing
  COMMAND ${_tidy_args} --expect-check bugprone-narrowing-conversions
          ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/tidy_narrowing.c)
set_tests_properties(cross.clang_tidy_rejects_float_narrowing PROPERTIES LABELS "cross" TIMEOUT 120)
