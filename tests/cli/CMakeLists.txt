sf_test(test_cli SOURCES test_cli.c LIBS)
target_compile_definitions(test_cli PRIVATE SILOFLOW_BIN="$<TARGET_FILE:siloflow>")
add_dependencies(test_cli siloflow)
set_tests_properties(test_cli PROPERTIES ENVIRONMENT "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/lsan.supp:print_suppressions=0")
