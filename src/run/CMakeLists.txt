sf_layer(sf_run sf_config sf_io sf_measure sf_silo sf_analysis sf_engine)
# summary.json records the version of the code that made it.
target_compile_definitions(sf_run PRIVATE SILOFLOW_VERSION="${PROJECT_VERSION}")
