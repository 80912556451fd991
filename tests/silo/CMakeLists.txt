sf_test(test_grain SOURCES test_grain.c LIBS sf_silo)
sf_test(test_place SOURCES test_place.c LIBS sf_silo)
sf_test(test_protocol SOURCES test_protocol.c LIBS sf_measure sf_silo)
sf_test(test_restart SOURCES test_restart.c LIBS sf_silo TIMEOUT 600)
# Minutes, not seconds: excluded from the default run by `ctest -LE slow`.
sf_test(test_validation SOURCES test_validation.c LIBS sf_measure sf_silo LABELS slow TIMEOUT 3600)
