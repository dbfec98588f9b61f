# SPDX-License-Identifier: MIT
# cross.isr_callgraph_rejects_*: link the fixture (tests/cross/fixtures/isr_callgraph/bad_isr.c,
# -DKIND=N) for the Cortex-M4F with libgcc, then run check_isr_callgraph.py on it with
# --expect-banned HELPER: passes only when the check finds that helper on servo_isr's path
# (the check can fail, and names what it finds).
foreach(v ARM_GCC OBJDUMP PYTHON CHECK SRC KIND HELPER OUT)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "isr_callgraph_fixture: -D${v}= missing")
  endif()
endforeach()
get_filename_component(dir ${OUT} DIRECTORY)
file(MAKE_DIRECTORY ${dir})
execute_process(COMMAND ${ARM_GCC} -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -O2
                        -DKIND=${KIND} -nostdlib -nostartfiles -Wl,-e,_start ${SRC} -lgcc -o ${OUT}
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "fixture link failed: ${err}")
endif()
execute_process(COMMAND ${PYTHON} ${CHECK} --objdump ${OBJDUMP} --elf ${OUT} --root servo_isr
                        --expect-banned ${HELPER}
                OUTPUT_VARIABLE out RESULT_VARIABLE rc)
message("${out}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "check_isr_callgraph.py did not find ${HELPER} on the fixture's servo_isr path")
endif()
