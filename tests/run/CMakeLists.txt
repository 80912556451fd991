sf_test(test_run SOURCES test_run.c LIBS sf_run)
set_tests_properties(test_run PROPERTIES ENVIRONMENT "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/lsan.supp:print_suppressions=0")
find_package(Threads REQUIRED)
target_link_libraries(test_run PRIVATE Threads::Threads)
