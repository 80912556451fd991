sf_test(test_engine_mass SOURCES test_mass.c LIBS sf_engine)
sf_test(test_engine_collide SOURCES test_collide.c LIBS sf_engine)
sf_test(test_engine_inputs SOURCES test_inputs.c LIBS sf_engine)
sf_test(test_engine_physics SOURCES test_physics.c LIBS sf_engine)
