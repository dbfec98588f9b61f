# SPDX-License-Identifier: MIT
# Compile every firmware/ source for a 16-bit-int target with the strict warning set.
# MSP430 has a 64 KiB address space, so the history capacity is a small board's
# (SERVO_N_MAX = 2000: 2 s of period at 1 kHz); the default 10000 is for 32-bit parts.
file(GLOB_RECURSE srcs ${SOURCES}/*.c)
set(incs)
foreach(d IN LISTS INCLUDES)
  if(EXISTS ${d})
    list(APPEND incs -I${d})
  endif()
endforeach()
set(failed 0)
foreach(s IN LISTS srcs)
  execute_process(
    COMMAND ${CLANG} --target=msp430-none-elf -ffreestanding -fsyntax-only -std=c11
            -isystem ${NEWLIB} ${incs} -DSERVO_N_MAX=2000
            -Wall -Wextra -Wconversion -Wdouble-promotion -Wshadow -Werror ${s}
    RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    set(failed 1)
  endif()
endforeach()
list(LENGTH srcs n)
if(failed)
  message(FATAL_ERROR "16-bit-int compile failed (see above)")
endif()
message(STATUS "16-bit-int compile: ${n} sources clean")
