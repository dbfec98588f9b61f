# SPDX-License-Identifier: MIT
# mps2-an386 (QEMU's Cortex-M4 with FPU): the drive firmware with the plant models (sim_plant) linked
# into the image, for processor-in-the-loop runs (tests/pil). Built only in a Cortex-M4F cross
# tree (boards/toolchain/arm_gcc.cmake); five images: one per plant, pil_paper.elf and pil_pmslm.elf,
# and pil_paper_capture.elf, pil_paper_capture_trig.elf and pil_paper_pp.elf (below).
if(NOT CMAKE_CROSSCOMPILING OR NOT SERVO_CPU STREQUAL "cortex-m4f")
  return()
endif()

set(QEMU_BOARD_DIR ${CMAKE_CURRENT_LIST_DIR})
set(QEMU_BOARD_STRICT -Wall -Wextra -Wconversion -Wdouble-promotion -Wshadow -Werror)

# The plant models as a target, the same library (sources and warning set) boards/host links:
# host_sim/plant's sim_plant, included here because a cross tree adds no host_sim folder.
if(NOT TARGET sim_plant)
  include(${PROJECT_SOURCE_DIR}/host_sim/plant/sim_plant.cmake)
endif()

# pil_paper_capture: the paper image with the capture recorder armed for the whole session
# (PIL_CAPTURE in pil_script.c): the interrupt's counts with a capture running (tests/pil).
# pil_paper_capture_trig: the same with a trigger the session meets on a moving tick
# (PIL_CAPTURE_TRIGGERED): the trigger's tick and the triggered capture's ticks counted.
# pil_paper_pp: the paper image on the smrc_pp form (PIL_LAW_PP in main.c: law_form 2 saved
# before servo_init, pil_script_boot_smrc_pp): the counts of the any-axis law (tests/pil).
foreach(plant paper pmslm paper_capture paper_capture_trig paper_pp)
  add_executable(pil_${plant}
    ${QEMU_BOARD_DIR}/src/startup.c ${QEMU_BOARD_DIR}/src/main.c ${QEMU_BOARD_DIR}/src/qemu_hal.c
    ${QEMU_BOARD_DIR}/src/pil_script.c ${QEMU_BOARD_DIR}/src/law_bench.c)
  set_target_properties(pil_${plant} PROPERTIES SUFFIX ".elf")
  target_include_directories(pil_${plant} PRIVATE ${QEMU_BOARD_DIR}/include)
  target_compile_options(pil_${plant} PRIVATE ${QEMU_BOARD_STRICT})
  if(plant STREQUAL "pmslm")
    target_compile_definitions(pil_${plant} PRIVATE PIL_PLANT_PMSLM)
  endif()
  if(plant STREQUAL "paper_capture")
    target_compile_definitions(pil_${plant} PRIVATE PIL_CAPTURE)
  endif()
  if(plant STREQUAL "paper_capture_trig")
    target_compile_definitions(pil_${plant} PRIVATE PIL_CAPTURE PIL_CAPTURE_TRIGGERED)
  endif()
  if(plant STREQUAL "paper_pp")
    target_compile_definitions(pil_${plant} PRIVATE PIL_LAW_PP)
  endif()
  target_link_libraries(pil_${plant} PRIVATE servo_app servo_core servo_hal sim_plant m)
  target_link_options(pil_${plant} PRIVATE -T${QEMU_BOARD_DIR}/mps2_an386.ld
                      -Wl,-Map=${CMAKE_BINARY_DIR}/pil_${plant}.map)
  set_target_properties(pil_${plant} PROPERTIES LINK_DEPENDS ${QEMU_BOARD_DIR}/mps2_an386.ld)
  if(CMAKE_SIZE)
    add_custom_command(TARGET pil_${plant} POST_BUILD COMMAND ${CMAKE_SIZE} $<TARGET_FILE:pil_${plant}>)
  endif()
endforeach()
add_custom_target(pil_images DEPENDS pil_paper pil_pmslm pil_paper_capture pil_paper_capture_trig
                  pil_paper_pp)

# In this cross tree (the cortex-m4-qemu test preset): each image under QEMU, its exit status
# the session's verdict. The comparison with the host's trace and the instruction counts need
# a host build: tests/pil in the test workflow.
find_program(QEMU_SYSTEM_ARM qemu-system-arm)
if(NOT QEMU_SYSTEM_ARM)
  if(SERVO_REQUIRE_ALL)
    message(FATAL_ERROR "qemu-system-arm missing: the PIL images cannot run (apt-get install qemu-system-arm)")
  endif()
  message(WARNING "qemu-system-arm missing: the PIL images are built, not run (apt-get install qemu-system-arm)")
  return()
endif()
enable_testing()
foreach(plant paper pmslm)
  add_test(NAME pil.image_${plant}
    COMMAND ${QEMU_SYSTEM_ARM} -M mps2-an386 -nographic -semihosting-config enable=on,target=native
            -icount shift=0,sleep=off -kernel $<TARGET_FILE:pil_${plant}>)
  set_tests_properties(pil.image_${plant} PROPERTIES LABELS "pil" TIMEOUT 600)
endforeach()
