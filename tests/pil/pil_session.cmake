# SPDX-License-Identifier: MIT
# One PIL session: the image under QEMU (its exit status is the session's verdict), the same
# session on the host (pil_host), and their traces compared line by line. Both run the same
# float32 core and the same plant code with -ffp-contract=off and no libm in the trace path
# (the plants use only + - * /, sqrt and floor, correctly rounded on both: glibc/SSE2 on the
# host, newlib and libgcc's soft double on the M4F), so the traces must be bit-identical: no
# tolerance is allowed.
file(MAKE_DIRECTORY ${OUT})
execute_process(COMMAND ${QEMU} -nographic -kernel ${IMAGE} INPUT_FILE /dev/null
                OUTPUT_FILE ${OUT}/image.trace ERROR_VARIABLE qerr RESULT_VARIABLE rc TIMEOUT 500)
if(NOT rc EQUAL 0)
  file(STRINGS ${OUT}/image.trace tail REGEX "^pil:")
  message(FATAL_ERROR "${PLANT} image: exit status ${rc} (${tail}) ${qerr}")
endif()
execute_process(COMMAND ${HOST} ${PLANT} OUTPUT_FILE ${OUT}/host.trace RESULT_VARIABLE rc TIMEOUT 120)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${PLANT} host session: exit status ${rc}")
endif()
file(STRINGS ${OUT}/image.trace img REGEX "^[0-9a-f]+ ")
file(STRINGS ${OUT}/host.trace host REGEX "^[0-9a-f]+ ")
list(LENGTH img n_img)
list(LENGTH host n_host)
if(n_img EQUAL 0 OR NOT n_img EQUAL n_host)
  message(FATAL_ERROR "${PLANT}: ${n_img} trace lines from the image, ${n_host} from the host")
endif()
math(EXPR last "${n_img} - 1")
foreach(i RANGE ${last})
  list(GET img ${i} a)
  list(GET host ${i} b)
  if(NOT a STREQUAL b)
    message(FATAL_ERROR "${PLANT}: first difference at line ${i} (k state flags y r u)\n  image: ${a}\n  host:  ${b}")
  endif()
endforeach()
message("${PLANT}: image and host traces bit-identical over ${n_img} ticks (k, state, flags, y, r, u)")
