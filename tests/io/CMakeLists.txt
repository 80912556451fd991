sf_test(test_io SOURCES test_io.c LIBS sf_io sf_silo PkgConfig::CAIRO)
