# SPDX-License-Identifier: MIT
# Configure and build the mps2-an386 PIL images in a Cortex-M4F cross tree of their own (-O2, and
# whole-program optimisation as the board images: CMAKE_INTERPROCEDURAL_OPTIMIZATION, -flto).
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SRC} -B ${BIN} -DCMAKE_TOOLCHAIN_FILE=${TOOLCHAIN}
                        -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSERVO_BUILD_TESTS=OFF
                        -DCMAKE_INTERPROCEDURAL_OPTIMIZATION=ON
                        -DCMAKE_PROJECT_INCLUDE=${HOOK}
                RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "PIL cross configure failed")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${BIN} -j2 --target pil_images RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "PIL cross build failed")
endif()
