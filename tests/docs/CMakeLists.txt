# SPDX-License-Identifier: MIT
# The documentation's checks: every relative link, anchor and repository path the docs name
# exists (docs.links), and docs/parameters.md is what servo_sim generates from k_params
# (docs.parameters_match_k_params), and the README's table of the interrupt's counts is
# tests/pil's (docs.counts_table_matches_pil); each with a fixture proving it fails.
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

# The README's table of the interrupt's counts is the stored counts, bold exactly where a ceiling
# is not met (check_counts_table.py); its fixture (a stale median, a wrong bold) must fail.
add_test(NAME docs.counts_table_matches_pil
         COMMAND ${Python3_EXECUTABLE} ${D}/check_counts_table.py --readme ${PROJECT_SOURCE_DIR}/README.md
                 --counts ${PROJECT_SOURCE_DIR}/tests/pil)
add_test(NAME docs.counts_table_rejects_stale_fixture
         COMMAND ${Python3_EXECUTABLE} ${D}/check_counts_table.py --readme ${D}/fixtures/counts_stale/README.md
                 --counts ${D}/fixtures/counts_stale)
set_tests_properties(docs.counts_table_matches_pil docs.counts_table_rejects_stale_fixture PROPERTIES LABELS unit)
set_tests_properties(docs.counts_table_rejects_stale_fixture PROPERTIES
  PASS_REGULAR_EXPRESSION "POSITIONING, counts[.]txt: max 591 is bold but within the ceiling 600.*TRACKING, SMRC engaged, counts_capture[.]txt: median 428, the stored count is 430.*counts-table: 2 problem[(]s[)]")
