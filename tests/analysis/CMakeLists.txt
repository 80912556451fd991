sf_test(test_stats SOURCES test_stats.c LIBS sf_analysis)
