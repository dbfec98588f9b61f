# SPDX-License-Identifier: MIT
# The SocketCAN transport, servoctl, the DBC against an independent reader, and the end-to-end
# session over a real SocketCAN interface in a guest kernel (label can). One file per part.
# A part missing from the tree is a configure error, never a silently smaller suite.
foreach(part socket servoctl commission dbc guest)
  include(${CMAKE_CURRENT_SOURCE_DIR}/${part}.cmake)
endforeach()
