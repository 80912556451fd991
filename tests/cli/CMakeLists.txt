sf_test(test_cli SOURCES test_cli.c LIBS)
target_compile_definitions(test_cli PRIVATE SILOFLOW_BIN="$<TARGET_FILE:siloflow>")
add_dependencies(test_cli siloflow)
