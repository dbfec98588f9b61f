# SPDX-License-Identifier: MIT
# The SocketCAN transport, servoctl, the DBC against an independent reader, and the end-to-end
# session over a real SocketCAN interface in a guest kernel (label can). One file per part.
foreach(part socket servoctl dbc guest)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${part}.cmake)
  endif()
endforeach()
