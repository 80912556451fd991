sf_test(test_grain SOURCES test_grain.c LIBS sf_silo)
