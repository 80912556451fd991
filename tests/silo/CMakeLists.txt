sf_test(test_grain SOURCES test_grain.c LIBS sf_silo)
sf_test(test_place SOURCES test_place.c LIBS sf_silo)
sf_test(test_protocol SOURCES test_protocol.c LIBS sf_measure sf_silo)
