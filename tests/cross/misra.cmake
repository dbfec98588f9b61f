# SPDX-License-Identifier: MIT
# MISRA C:2012 (issue 11, "Static analysis"): cppcheck's misra addon over firmware/ and hal/;
# every finding must be covered by the deviation list tests/cross/misra_deviations.txt, whose
# records docs/misra/deviations.md explains one by one. Included by tests/cross/CMakeLists.txt
# (after its python3 check). The production configuration is analysed: the build's include
# directories, C11, no SERVO_APP_FAULT_INJECTION (the test-only hooks are not shipped).
find_program(CPPCHECK_EXE cppcheck)
set(_misra_addon_hints /usr/lib/x86_64-linux-gnu/cppcheck/addons /usr/lib/aarch64-linux-gnu/cppcheck/addons
    /usr/share/cppcheck/addons /usr/lib/cppcheck/addons /usr/local/share/cppcheck/addons)
if(CPPCHECK_EXE)
  get_filename_component(_cppcheck_bin ${CPPCHECK_EXE} DIRECTORY)
  list(APPEND _misra_addon_hints ${_cppcheck_bin}/addons ${_cppcheck_bin}/../share/cppcheck/addons)
endif()
find_file(CPPCHECK_MISRA_ADDON misra.py PATHS ${_misra_addon_hints} NO_DEFAULT_PATH)
if(NOT CPPCHECK_EXE OR NOT CPPCHECK_MISRA_ADDON)
  if(SERVO_REQUIRE_ALL)
    message(FATAL_ERROR "cppcheck or its misra addon (misra.py) missing: the MISRA C:2012 check cannot run "
                        "(apt-get install cppcheck)")
  endif()
  message(WARNING "cppcheck or its misra addon missing: MISRA C:2012 check skipped")
  return()
endif()

set(_misra_args
  ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/misra_check.py
  --cppcheck ${CPPCHECK_EXE} --addon ${CPPCHECK_MISRA_ADDON}
  --deviations ${CMAKE_CURRENT_SOURCE_DIR}/misra_deviations.txt --root ${PROJECT_SOURCE_DIR}
  -U__cplusplus -USERVO_APP_FAULT_INJECTION
  -I ${PROJECT_SOURCE_DIR}/firmware/include -I ${PROJECT_SOURCE_DIR}/firmware/app/include
  -I ${PROJECT_SOURCE_DIR}/hal/include)
add_test(NAME cross.misra_c2012
  COMMAND ${_misra_args} --build-dir ${CMAKE_CURRENT_BINARY_DIR}/misra_cppcheck
          ${PROJECT_SOURCE_DIR}/firmware ${PROJECT_SOURCE_DIR}/hal)
set_tests_properties(cross.misra_c2012 PROPERTIES LABELS "cross" TIMEOUT 600)

# The check fails on a finding the list does not cover, and names its rule.
add_test(NAME cross.misra_rejects_new_finding
  COMMAND ${_misra_args} --build-dir ${CMAKE_CURRENT_BINARY_DIR}/misra_cppcheck_fixture
          --expect-rule 15.6 ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/misra_new_finding.c)
set_tests_properties(cross.misra_rejects_new_finding PROPERTIES LABELS "cross" TIMEOUT 120)
