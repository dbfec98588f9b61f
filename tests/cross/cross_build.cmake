# SPDX-License-Identifier: MIT
# Configure and build the firmware for Cortex-M4F, then print its size.
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SRC} -B ${BIN} -DCMAKE_TOOLCHAIN_FILE=${TOOLCHAIN}
                        -DCMAKE_BUILD_TYPE=MinSizeRel -DSERVO_BUILD_TESTS=OFF
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cross configure failed")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${BIN} -j2 RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cross build failed")
endif()
file(GLOB_RECURSE libs ${BIN}/*.a)
execute_process(COMMAND arm-none-eabi-size -t ${libs})
