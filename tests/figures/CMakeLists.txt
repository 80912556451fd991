sf_test(test_figures SOURCES test_figures.c LIBS sf_figures)
