# SPDX-License-Identifier: MIT
# cross.stm32g474_build: configure with the stm32g474 preset's settings in a tree of its own
# (cmake --preset stm32g474 -B BIN), build the image, and bound what the build reports
# (servo_g474.report, written by stack_depth.py after the link):
#   flash (.isr_vector + .text + .ARM.exidx + .data) <= FLASH_MAX
#   RAM (.data + .bss + the reserved stack)          <= RAM_MAX
#   the control interrupt's worst stack depth        <= ISR_STACK_MAX
#   background depth + interrupt depth               <= the stack the linker script reserves
# and no recursion, unresolved indirect call or unknown callee on either call tree.
foreach(v SRC BIN FLASH_MAX RAM_MAX ISR_STACK_MAX)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "g474_build_check: -D${v}= missing")
  endif()
endforeach()
execute_process(COMMAND ${CMAKE_COMMAND} --preset stm32g474 -B ${BIN}
                WORKING_DIRECTORY ${SRC} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "stm32g474 configure failed")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${BIN} --target servo_g474 -j2 RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "stm32g474 build failed (strict warnings, the link, or stack_depth.py's checks)")
endif()
set(report ${BIN}/boards/stm32g474-nucleo/servo_g474.report)
file(STRINGS ${report} lines)
foreach(l IN LISTS lines)
  if(l MATCHES "^([a-z_]+)=([0-9]+)$")
    set(R_${CMAKE_MATCH_1} ${CMAKE_MATCH_2})
  endif()
  message(STATUS "${l}")
endforeach()
foreach(k flash_bytes ram_bytes isr_stack_bytes stack_need_bytes stack_reserved_bytes problems)
  if(NOT DEFINED R_${k})
    message(FATAL_ERROR "${report}: no ${k}")
  endif()
endforeach()
set(fail "")
if(R_flash_bytes GREATER FLASH_MAX)
  string(APPEND fail "flash ${R_flash_bytes} > ${FLASH_MAX}; ")
endif()
if(R_ram_bytes GREATER RAM_MAX)
  string(APPEND fail "RAM ${R_ram_bytes} > ${RAM_MAX}; ")
endif()
if(R_isr_stack_bytes GREATER ISR_STACK_MAX)
  string(APPEND fail "control-interrupt stack ${R_isr_stack_bytes} > ${ISR_STACK_MAX}; ")
endif()
if(R_stack_need_bytes GREATER R_stack_reserved_bytes)
  string(APPEND fail "stack need ${R_stack_need_bytes} > reserved ${R_stack_reserved_bytes}; ")
endif()
if(NOT R_problems EQUAL 0)
  string(APPEND fail "${R_problems} call-graph problems; ")
endif()
if(fail)
  message(FATAL_ERROR "stm32g474 bounds: ${fail}")
endif()
message(STATUS "stm32g474: flash ${R_flash_bytes} <= ${FLASH_MAX}, RAM ${R_ram_bytes} <= ${RAM_MAX}, "
               "ISR stack ${R_isr_stack_bytes} <= ${ISR_STACK_MAX}, stack need ${R_stack_need_bytes} <= ${R_stack_reserved_bytes}")
