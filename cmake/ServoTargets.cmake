# SPDX-License-Identifier: MIT
# Helpers that build a host library or program twice: plain, and (when SERVO_SANITIZERS is on)
# as <name>_san under AddressSanitizer + UndefinedBehaviorSanitizer. A workflow preset has one
# configure preset, so the sanitized variants live beside the plain ones in the same tree.

set(SERVO_STRICT_C_FLAGS -Wall -Wextra -Wconversion -Wdouble-promotion -Wshadow -Werror)
set(SERVO_SAN_FLAGS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)

# Variants this build makes: "plain" always (no suffix), "san" with sanitizers (host only;
# suffix _san). foreach() skips empty list items, hence names rather than bare suffixes.
set(SERVO_VARIANTS plain)
if(SERVO_SANITIZERS AND NOT CMAKE_CROSSCOMPILING)
  list(APPEND SERVO_VARIANTS san)
endif()
macro(servo_variant_suffix var)
  if(var_name STREQUAL "san")
    set(v "_san")
  else()
    set(v "")
  endif()
endmacro()

# servo_add_library(<name> SOURCES ... [INCLUDES ...] [DEPENDS <our libs>...] [LIBS <system libs>...]
#                   [OPTIONS <private compile options>...])
function(servo_add_library name)
  cmake_parse_arguments(A "" "" "SOURCES;INCLUDES;DEPENDS;LIBS;OPTIONS" ${ARGN})
  foreach(var_name IN LISTS SERVO_VARIANTS)
    servo_variant_suffix(v)
    add_library(${name}${v} STATIC ${A_SOURCES})
    target_include_directories(${name}${v} PUBLIC ${A_INCLUDES})
    target_compile_options(${name}${v} PRIVATE ${A_OPTIONS})
    foreach(d IN LISTS A_DEPENDS)
      target_link_libraries(${name}${v} PUBLIC ${d}${v})
    endforeach()
    target_link_libraries(${name}${v} PUBLIC ${A_LIBS})
    if(v STREQUAL "_san")
      target_compile_options(${name}${v} PUBLIC ${SERVO_SAN_FLAGS})
      target_link_options(${name}${v} PUBLIC ${SERVO_SAN_FLAGS})
    endif()
  endforeach()
endfunction()

# servo_add_program(<name> SOURCES ... [DEPENDS ...] [LIBS ...] [OPTIONS ...])
function(servo_add_program name)
  cmake_parse_arguments(A "" "" "SOURCES;DEPENDS;LIBS;OPTIONS" ${ARGN})
  foreach(var_name IN LISTS SERVO_VARIANTS)
    servo_variant_suffix(v)
    add_executable(${name}${v} ${A_SOURCES})
    target_compile_options(${name}${v} PRIVATE ${A_OPTIONS})
    foreach(d IN LISTS A_DEPENDS)
      target_link_libraries(${name}${v} PRIVATE ${d}${v})
    endforeach()
    target_link_libraries(${name}${v} PRIVATE ${A_LIBS})
    if(v STREQUAL "_san")
      target_compile_options(${name}${v} PRIVATE ${SERVO_SAN_FLAGS})
      target_link_options(${name}${v} PRIVATE ${SERVO_SAN_FLAGS})
    endif()
  endforeach()
endfunction()

# servo_add_gtest(<name> SOURCES ... [DEPENDS ...] [LIBS ...] LABELS <one label> [TIMEOUT s])
# One line per test program (as PX4's px4_add_gtest): builds <name> (and <name>_san), links
# GoogleTest, and registers every TEST with gtest_discover_tests; the sanitized copies get the
# name prefix "san." (select them with ctest -R '^san[.]'). CMake 3.25's gtest_discover_tests
# splits a list-valued property into separate arguments, so a test gets exactly one label here;
# a directory that wants more sets the LABELS directory property (it applies to all its tests).
function(servo_add_gtest name)
  cmake_parse_arguments(A "" "TIMEOUT;LABELS" "SOURCES;DEPENDS;LIBS" ${ARGN})
  if(NOT A_LABELS)
    message(FATAL_ERROR "servo_add_gtest(${name}): give exactly one label")
  endif()
  if(NOT A_TIMEOUT)
    set(A_TIMEOUT 300)
  endif()
  foreach(var_name IN LISTS SERVO_VARIANTS)
    servo_variant_suffix(v)
    add_executable(${name}${v} ${A_SOURCES})
    foreach(d IN LISTS A_DEPENDS)
      target_link_libraries(${name}${v} PRIVATE ${d}${v})
    endforeach()
    target_link_libraries(${name}${v} PRIVATE ${A_LIBS} GTest::gtest GTest::gtest_main)
    set(prefix "")
    if(v STREQUAL "_san")
      target_compile_options(${name}${v} PRIVATE ${SERVO_SAN_FLAGS})
      target_link_options(${name}${v} PRIVATE ${SERVO_SAN_FLAGS})
      set(prefix "san.")
    endif()
    gtest_discover_tests(${name}${v}
      TEST_PREFIX "${prefix}"
      DISCOVERY_TIMEOUT 60
      PROPERTIES LABELS ${A_LABELS} TIMEOUT ${A_TIMEOUT})
  endforeach()
endfunction()

# servo_cli_test(<test name> ARGS ... [PRE ...] RC <status> [STDOUT <re>] [STDERR <re>]
#                [CSV <file> CSV_HEADER <re>] LABELS ...)
# A check of servo_sim's command-line contract: exit status and what it prints. {TMP} in ARGS,
# PRE and CSV names a folder of this test's own under the build tree. Give LABELS before a
# regex holding '[': CMake does not split a list inside unbalanced brackets.
function(servo_cli_test name)
  cmake_parse_arguments(A "" "RC;STDOUT;STDERR;CSV;CSV_HEADER" "ARGS;PRE;LABELS" ${ARGN})
  add_test(NAME ${name}
    COMMAND ${CMAKE_COMMAND} "-DEXE=$<TARGET_FILE:servo_sim>" "-DARGS=${A_ARGS}"
            "-DPRE=${A_PRE}" "-DRC=${A_RC}" "-DSTDOUT_RE=${A_STDOUT}" "-DSTDERR_RE=${A_STDERR}"
            "-DCSV=${A_CSV}" "-DCSV_HEADER_RE=${A_CSV_HEADER}"
            "-DTMP=${CMAKE_CURRENT_BINARY_DIR}/tmp/${name}"
            -P ${PROJECT_SOURCE_DIR}/cmake/servo_cli_check.cmake)
  set_tests_properties(${name} PROPERTIES LABELS "${A_LABELS}" TIMEOUT 120)
endfunction()
