# SPDX-License-Identifier: MIT
# Configure with boards/toolchain/ti-c2000.cmake and no TI compiler (C2000_CGT_ROOT = an empty
# folder): the configure must fail with exactly one CMake error, the toolchain's message.
# -DSRC= -DBIN=
file(REMOVE_RECURSE ${BIN})
file(MAKE_DIRECTORY ${BIN}/no-cgt)
execute_process(
  COMMAND ${CMAKE_COMMAND} -S ${SRC} -B ${BIN}/tree
          -DCMAKE_TOOLCHAIN_FILE=${SRC}/boards/toolchain/ti-c2000.cmake
          -DC2000_CGT_ROOT=${BIN}/no-cgt -DSERVO_BUILD_TESTS=OFF
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
string(REGEX MATCHALL "CMake Error" errors "${out}${err}")
list(LENGTH errors n_errors)
if(rc EQUAL 0)
  message(FATAL_ERROR "configure without cl2000 succeeded; it must stop")
endif()
if(NOT n_errors EQUAL 1 OR NOT err MATCHES "TI C2000 compiler not found")
  message(FATAL_ERROR "expected one error naming the missing compiler, got ${n_errors}:\n${err}")
endif()
message(STATUS "configure without cl2000 stopped with one error:\n${err}")
