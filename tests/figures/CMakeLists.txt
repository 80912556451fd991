sf_test(test_figures SOURCES test_figures.c LIBS sf_figures)
# fontconfig (behind PLplot's and cairo's text) keeps its caches until exit.
set_tests_properties(test_figures PROPERTIES ENVIRONMENT
                     "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/lsan.supp:print_suppressions=0")
