# Cell fields, outlet profiles and their geometry; GEOS is the overlap oracle (tests only).
if(GEOS_FOUND)
  sf_test(test_overlap SOURCES test_overlap.c LIBS sf_measure PkgConfig::GEOS PkgConfig::GSL)
else()
  message(WARNING "GEOS not found: test_overlap is not built (apt-get install libgeos-dev)")
endif()
sf_test(test_fields SOURCES test_fields.c LIBS sf_measure)
sf_test(test_profiles SOURCES test_profiles.c LIBS sf_measure)
sf_test(test_nlfit SOURCES test_nlfit.c LIBS sf_analysis PkgConfig::GSL)
sf_test(test_flow_rate SOURCES test_flow_rate.c LIBS sf_measure)
sf_test(test_fields_io SOURCES test_fields_io.c LIBS sf_io sf_measure PkgConfig::CAIRO)
sf_test(test_fields_pile SOURCES test_fields_pile.c LIBS sf_measure sf_silo)
sf_test(test_fields_run SOURCES test_fields_run.c LIBS sf_run)
# cairo's text goes through fontconfig, whose process-wide cache is never freed.
set_tests_properties(test_fields_io test_fields_run PROPERTIES ENVIRONMENT
                     "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/lsan.supp:print_suppressions=0")
sf_test(test_contacts SOURCES test_contacts.c LIBS sf_measure sf_silo)
sf_test(test_avalanches SOURCES test_avalanches.c LIBS sf_measure)
