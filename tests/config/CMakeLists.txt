sf_test(test_config SOURCES test_config.c LIBS sf_config)
target_compile_definitions(test_config PRIVATE SF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
sf_test(test_grammar SOURCES test_grammar.c LIBS sf_study)
