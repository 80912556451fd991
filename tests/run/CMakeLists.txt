sf_test(test_run SOURCES test_run.c LIBS sf_run)
