# SPDX-License-Identifier: MIT
# The documentation's checks: every relative link, anchor and repository path the docs name
# exists (docs.links), and docs/parameters.md is what servo_sim generates from k_params
# (docs.parameters_match_k_params); each with a fixture proving it fails.
find_package(Python3 COMPONENTS Interpreter)
if(NOT Python3_Interpreter_FOUND)
  if(SERVO_REQUIRE_ALL)
    message(FATAL_ERROR "python3 not found: the documentation checks cannot run")
  endif()
  message(WARNING "python3 not found: the documentation checks are skipped")
  return()
endif()
set(D ${CMAKE_CURRENT_SOURCE_DIR})

add_test(NAME docs.links COMMAND ${Python3_EXECUTABLE} ${D}/check_links.py --root ${PROJECT_SOURCE_DIR})
# The fixture holds exactly four problems: a missing page, a missing anchor in another page, a
# missing anchor in its own page and a backticked path that does not exist.
add_test(NAME docs.links_rejects_broken_fixture
         COMMAND ${Python3_EXECUTABLE} ${D}/check_links.py --root ${D}/fixtures/broken)
set_tests_properties(docs.links docs.links_rejects_broken_fixture PROPERTIES LABELS unit)
set_tests_properties(docs.links_rejects_broken_fixture PROPERTIES
  PASS_REGULAR_EXPRESSION "no_such_page[.]md.*safety[.]md#no-such-heading.*#nowhere.*firmware/app/src/no_such_file[.]c.*4 problem[(]s[)]")

if(TARGET servo_sim)
  add_test(NAME docs.parameters_match_k_params
           COMMAND ${Python3_EXECUTABLE} ${D}/check_params_md.py $<TARGET_FILE:servo_sim>
                   ${PROJECT_SOURCE_DIR}/docs/parameters.md)
  # A stale table (stall_travel_mm's default 0.4 instead of 0.5) must be reported.
  add_test(NAME docs.parameters_check_rejects_stale_table
           COMMAND ${Python3_EXECUTABLE} ${D}/check_params_md.py $<TARGET_FILE:servo_sim>
                   ${D}/fixtures/parameters_stale.md)
  set_tests_properties(docs.parameters_match_k_params docs.parameters_check_rejects_stale_table
                       PROPERTIES LABELS sim)
  set_tests_properties(docs.parameters_check_rejects_stale_table PROPERTIES
    PASS_REGULAR_EXPRESSION "[+][|] 30 [|] `stall_travel_mm` [|] f32 [|] mm [|] 0 [|] 1000 [|] 0[.]5 .*differs from k_params")
endif()
