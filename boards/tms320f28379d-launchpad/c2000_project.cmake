# SPDX-License-Identifier: MIT
# Included at the end of project() when configuring with boards/toolchain/ti-c2000.cmake
# (CMAKE_PROJECT_INCLUDE). It adds this board, and at the end of the top-level CMakeLists turns
# the GCC-style options the portable libraries carry into nothing TI's cl2000 would misread:
# -W..., -f..., -std=... are dropped (cl2000 gets its own strictness from the toolchain file)
# and the "m" library (libm is part of TI's libc.a) is removed. Nothing outside this folder
# and the toolchain file changes for the port.
if(C2000_CGT_ERROR)
  message(FATAL_ERROR "${C2000_CGT_ERROR}") # set by ti-c2000.cmake: no compiler, one message
endif()
if(NOT PROJECT_NAME STREQUAL "smrc_servo")
  return() # try_compile projects
endif()
include_guard(GLOBAL)

function(servo_c2000_finish)
  set(dirs ${CMAKE_SOURCE_DIR})
  set(targets)
  while(dirs)
    list(POP_FRONT dirs d)
    get_property(t DIRECTORY ${d} PROPERTY BUILDSYSTEM_TARGETS)
    list(APPEND targets ${t})
    get_property(s DIRECTORY ${d} PROPERTY SUBDIRECTORIES)
    list(APPEND dirs ${s})
  endwhile()
  foreach(t IN LISTS targets)
    get_target_property(type ${t} TYPE)
    if(type STREQUAL "UTILITY")
      continue()
    endif()
    set(props INTERFACE_COMPILE_OPTIONS INTERFACE_LINK_LIBRARIES)
    if(NOT type STREQUAL "INTERFACE_LIBRARY")
      list(APPEND props COMPILE_OPTIONS LINK_LIBRARIES)
    endif()
    foreach(p IN LISTS props)
      get_target_property(v ${t} ${p})
      if(v)
        if(p MATCHES "COMPILE_OPTIONS")
          list(FILTER v EXCLUDE REGEX "^-(W|f|std=)")
        else()
          list(REMOVE_ITEM v m)
        endif()
        set_property(TARGET ${t} PROPERTY ${p} "${v}")
      endif()
    endforeach()
  endforeach()
  # f28379d_flash.cmd names the control-path objects as members of these two archives.
  set_target_properties(servo_app servo_core PROPERTIES PREFIX "lib" SUFFIX ".a")
  message(STATUS "c2000: board tms320f28379d-launchpad added, GCC-only options removed from ${CMAKE_PROJECT_NAME}'s targets")
endfunction()

# The board now (its links to servo_app/servo_core resolve at generate time); the rest at the
# end of the top-level CMakeLists, once every target exists (subdirectories cannot be added from
# a deferred call).
add_subdirectory(${CMAKE_CURRENT_LIST_DIR} ${CMAKE_BINARY_DIR}/boards/tms320f28379d-launchpad)
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL servo_c2000_finish)
