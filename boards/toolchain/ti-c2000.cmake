# SPDX-License-Identifier: MIT
# TI C2000 code generation tools (cl2000) for the TMS320F28379D (C28x + FPU32 + TMU0 + VCU2),
# EABI. Give the tools' root with -DC2000_CGT_ROOT=<dir holding bin/cl2000> (the c2000 preset
# takes it from the environment variable C2000_CGT_ROOT). Without the compiler the configure
# stops here with one message. The board folder is added by
# boards/tms320f28379d-launchpad/c2000_project.cmake (CMAKE_PROJECT_INCLUDE, set below).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR c2000)

if(NOT C2000_CGT_ROOT AND DEFINED ENV{C2000_CGT_ROOT})
  set(C2000_CGT_ROOT "$ENV{C2000_CGT_ROOT}")
endif()
set(C2000_CGT_ROOT "${C2000_CGT_ROOT}" CACHE PATH "TI C2000 code generation tools root (contains bin/cl2000)")
list(APPEND CMAKE_TRY_COMPILE_PLATFORM_VARIABLES C2000_CGT_ROOT)

if(NOT CMAKE_PROJECT_INCLUDE)
  set(CMAKE_PROJECT_INCLUDE "${CMAKE_CURRENT_LIST_DIR}/../tms320f28379d-launchpad/c2000_project.cmake")
endif()

if(NOT C2000_CGT_ROOT OR NOT EXISTS "${C2000_CGT_ROOT}/bin/cl2000")
  # A FATAL_ERROR here would not stop project(): it would go on and add three more errors.
  # Instead skip the compiler checks and let c2000_project.cmake (run right after project())
  # stop the configure with this one message.
  if(C2000_CGT_ROOT)
    set(C2000_CGT_WHY "\"${C2000_CGT_ROOT}/bin/cl2000\" does not exist")
  else()
    set(C2000_CGT_WHY "C2000_CGT_ROOT is not set")
  endif()
  set(C2000_CGT_ERROR
    "TI C2000 compiler not found: ${C2000_CGT_WHY}. Install TI's "
    "C2000 code generation tools (https://www.ti.com/tool/C2000-CGT, or with Code Composer Studio) "
    "and configure with -DC2000_CGT_ROOT=<path to ti-cgt-c2000_xx.x.x.LTS> or set the environment "
    "variable C2000_CGT_ROOT (the folder that holds bin/cl2000).")
  string(REPLACE ";" "" C2000_CGT_ERROR "${C2000_CGT_ERROR}")
  set(CMAKE_C_COMPILER "${CMAKE_COMMAND}")
  set(CMAKE_CXX_COMPILER "${CMAKE_COMMAND}")
  set(CMAKE_C_COMPILER_FORCED TRUE)
  set(CMAKE_CXX_COMPILER_FORCED TRUE)
  return()
endif()

set(CMAKE_C_COMPILER "${C2000_CGT_ROOT}/bin/cl2000")
set(CMAKE_CXX_COMPILER "${C2000_CGT_ROOT}/bin/cl2000")
set(CMAKE_ASM_COMPILER "${C2000_CGT_ROOT}/bin/cl2000")
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

set(C2000_CPU_FLAGS "-v28 -ml -mt --float_support=fpu32 --tmu_support=tmu0 --vcu_support=vcu2 --abi=eabi")
set(C2000_C_FLAGS "${C2000_CPU_FLAGS} --c11 --fp_mode=strict --gen_func_subsections=on --display_error_number --emit_warnings_as_errors --diag_warning=225 -I${C2000_CGT_ROOT}/include")
set(CMAKE_C_FLAGS_INIT "${C2000_C_FLAGS}")
set(CMAKE_CXX_FLAGS_INIT "${C2000_CPU_FLAGS}")
set(CMAKE_ASM_FLAGS_INIT "${C2000_CPU_FLAGS}")
set(CMAKE_C_FLAGS_RELEASE_INIT "-O2 --opt_for_speed=5")
set(CMAKE_EXE_LINKER_FLAGS_INIT "")

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
