# Source formatting: the directories listed in scripts/check_format.sh must be unchanged by
# clang-format with the root .clang-format (a formatting diff fails the run). Takes ~2 s.
add_test(NAME format_check COMMAND ${PROJECT_SOURCE_DIR}/scripts/check_format.sh)
set_tests_properties(format_check PROPERTIES LABELS "format")
