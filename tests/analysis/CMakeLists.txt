sf_test(test_stats SOURCES test_stats.c LIBS sf_analysis)
sf_test(test_arch SOURCES test_arch.c LIBS sf_analysis)
sf_test(test_sizes SOURCES test_sizes.c LIBS sf_analysis)
