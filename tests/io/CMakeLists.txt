sf_test(test_io SOURCES test_io.c LIBS sf_io sf_silo PkgConfig::CAIRO)
set_tests_properties(test_io PROPERTIES ENVIRONMENT "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/lsan.supp:print_suppressions=0")
sf_test(test_run_record SOURCES test_run_record.c LIBS sf_io)
