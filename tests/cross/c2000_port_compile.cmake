# SPDX-License-Identifier: MIT
# Compile every source of the TMS320F28379D port without TI's compiler, against its own register
# header and the TI keyword shim (board_f28379d/ti_shim.h), strict warnings as errors, three ways:
#   arm-none-eabi (32-bit, an object file: a whole compile, as for C28x's 32-bit long/pointers),
#   msp430 (16-bit int as on C28x, syntax and conversions), host gcc/cc (LP64: catches a 64-bit
#   "long" assumption). -DCLANG= -DCC= -DNEWLIB= -DINCLUDES=a;b -DSOURCES=dir[;dir] -DOBJ=dir
set(srcs)
foreach(d IN LISTS SOURCES)
  file(GLOB s ${d}/*.c)
  list(APPEND srcs ${s})
endforeach()
set(incs)
foreach(d IN LISTS INCLUDES)
  list(APPEND incs -I${d})
endforeach()
set(warn -std=c11 -Wall -Wextra -Wpedantic -Wconversion -Wsign-conversion -Wdouble-promotion
         -Wshadow -Wmissing-prototypes -Wstrict-prototypes -Wundef -Wcast-qual -Werror)
file(MAKE_DIRECTORY ${OBJ})
set(failed 0)
set(n 0)
foreach(s IN LISTS srcs)
  get_filename_component(stem ${s} NAME_WE)
  foreach(how arm msp430 host)
    if(how STREQUAL "arm")
      set(cmd ${CLANG} --target=arm-none-eabi -mcpu=cortex-m4 -ffreestanding -isystem ${NEWLIB}
              ${incs} ${warn} -c ${s} -o ${OBJ}/${stem}.o)
    elseif(how STREQUAL "msp430")
      set(cmd ${CLANG} --target=msp430-none-elf -ffreestanding -isystem ${NEWLIB} ${incs} ${warn}
              -fsyntax-only ${s})
    else()
      set(cmd ${CC} ${incs} ${warn} -fsyntax-only ${s})
    endif()
    execute_process(COMMAND ${cmd} RESULT_VARIABLE rc)
    math(EXPR n "${n} + 1")
    if(NOT rc EQUAL 0)
      message("FAILED (${how}): ${s}")
      set(failed 1)
    endif()
  endforeach()
endforeach()
list(LENGTH srcs ns)
if(failed OR ns EQUAL 0)
  message(FATAL_ERROR "c2000 port compile failed (see above)")
endif()
message(STATUS "c2000 port compile: ${ns} sources x 3 targets (arm object, msp430 16-bit int, host LP64) clean")
