# SPDX-License-Identifier: MIT
# Link the whole drive (firmware/ + the TMS320F28379D port, TI keywords shimmed) into one
# arm-none-eabi executable: no symbol may stay undefined, so the port provides everything the
# firmware calls and main() is there. The linker symbols of f28379d_flash.cmd and the shim's IER/
# IFR stand-ins are given with --defsym; the image is never run. -DARM_GCC= -DINCLUDES= -DDIRS= -DOUT=
set(srcs)
foreach(d IN LISTS DIRS)
  file(GLOB_RECURSE s ${d}/*.c)
  list(APPEND srcs ${s})
endforeach()
set(incs)
foreach(d IN LISTS INCLUDES)
  list(APPEND incs -I${d})
endforeach()
execute_process(
  COMMAND ${ARM_GCC} -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -std=c11 -O1
          -ffunction-sections -fdata-sections ${incs} -Wall -Wextra -Wconversion -Werror ${srcs}
          -specs=nano.specs -specs=nosys.specs -Wl,--gc-sections
          -Wl,--defsym=RamfuncsLoadStart=0x0 -Wl,--defsym=RamfuncsLoadEnd=0x0
          -Wl,--defsym=RamfuncsRunStart=0x0 -Wl,--defsym=f28_shim_ier=0x20000000
          -Wl,--defsym=f28_shim_ifr=0x20000002 -lm -o ${OUT}
  RESULT_VARIABLE rc)
list(LENGTH srcs n)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "c2000 port link failed (see above)")
endif()
message(STATUS "c2000 port link: ${n} sources (firmware + board) linked, no undefined symbol")
