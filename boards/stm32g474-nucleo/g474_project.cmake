# SPDX-License-Identifier: MIT
# Included at the end of project() (CMAKE_PROJECT_INCLUDE, set by the stm32g474 preset) when
# configuring with boards/toolchain/arm_gcc.cmake: every target gets -fstack-usage and
# -fcallgraph-info=su (GCC >= 12: one .su and one .ci file beside each object, read by
# stack_depth.py) and this board is added. Nothing outside this folder changes for the port.
if(NOT PROJECT_NAME STREQUAL "smrc_servo")
  return() # try_compile projects
endif()
include_guard(GLOBAL)
if(NOT CMAKE_C_COMPILER_ID STREQUAL "GNU" OR CMAKE_C_COMPILER_VERSION VERSION_LESS 12)
  message(FATAL_ERROR "stm32g474: arm-none-eabi-gcc 12 or newer is needed (-fcallgraph-info)")
endif()
add_compile_options(-fstack-usage -fcallgraph-info=su)
# With whole-program optimisation (the preset's CMAKE_INTERPROCEDURAL_OPTIMIZATION) the code is
# generated at the link, in partitions: the link writes their call graphs (ltrans/*.ltrans.ci,
# -dumpdir; boards/stm32g474-nucleo/CMakeLists.txt clears them before each link), and the
# compile writes none.
if(CMAKE_INTERPROCEDURAL_OPTIMIZATION)
  set(G474_LTRANS_DIR ${CMAKE_BINARY_DIR}/ltrans)
  file(MAKE_DIRECTORY ${G474_LTRANS_DIR})
  add_link_options(-fstack-usage -fcallgraph-info=su "SHELL:-dumpdir ${G474_LTRANS_DIR}/")
endif()
add_subdirectory(${CMAKE_CURRENT_LIST_DIR} ${CMAKE_BINARY_DIR}/boards/stm32g474-nucleo)
