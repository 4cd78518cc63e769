# Source checks that need no build of their own. function_size.sh runs clang-tidy's
# readability-function-size (no function in daemon/ or net/ over 100 lines); the two self-tests
# prove on fixtures that it refuses 101 lines and accepts 100, in about a second each.
add_test(NAME lint.function_size_refuses_101_lines
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/function_size.sh - ${CMAKE_CURRENT_SOURCE_DIR}/too_long.cpp)
set_tests_properties(lint.function_size_refuses_101_lines PROPERTIES LABELS unit
  PASS_REGULAR_EXPRESSION "function 'TooLong' exceeds")
add_test(NAME lint.function_size_accepts_100_lines
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/function_size.sh - ${CMAKE_CURRENT_SOURCE_DIR}/within.cpp)
set_tests_properties(lint.function_size_accepts_100_lines PROPERTIES LABELS unit)
# The tree (every source under the paths below, and their headers; minutes on two cores).
# setup.sh configures with it on, so the README's test command and CI run it; a plain configure
# leaves it off.
option(MERGEMU_LINT_FUNCTION_SIZE "register lint.function_size over the tree" OFF)
set(MERGEMU_LINT_FUNCTION_SIZE_PATHS daemon net)
if(MERGEMU_LINT_FUNCTION_SIZE)
  add_test(NAME lint.function_size
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/function_size.sh ${PROJECT_BINARY_DIR}
      ${MERGEMU_LINT_FUNCTION_SIZE_PATHS})
  set_tests_properties(lint.function_size PROPERTIES LABELS lint TIMEOUT 3600)
endif()
# Every row of docs/reliability.md's tables names a ctest test and every test it names exists
# (reliability_tests.sh): the fault table CI runs is the one the page shows.
add_test(NAME lint.reliability_rows_name_ctest_tests
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/reliability_tests.sh ${PROJECT_SOURCE_DIR}/docs/reliability.md
    ${PROJECT_BINARY_DIR})
set_tests_properties(lint.reliability_rows_name_ctest_tests PROPERTIES LABELS unit)
