sf_test(test_cli SOURCES test_cli.c LIBS)
target_compile_definitions(test_cli PRIVATE SILOFLOW_BIN="$<TARGET_FILE:siloflow>")
add_dependencies(test_cli siloflow)
set_tests_properties(test_cli PROPERTIES ENVIRONMENT "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/lsan.supp:print_suppressions=0")

# Every siloflow command of README.md, with the result it promises (label paper: it runs
# `siloflow paper --quick`, so the sanitizer run leaves it out as it does paper_quick).
add_test(NAME readme_commands
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/readme.sh $<TARGET_FILE:siloflow> ${PROJECT_SOURCE_DIR})
set_tests_properties(readme_commands PROPERTIES LABELS "paper" TIMEOUT 900 ENVIRONMENT
                     "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/lsan.supp:print_suppressions=0")
