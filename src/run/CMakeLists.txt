sf_layer(sf_run sf_config sf_io sf_measure sf_silo sf_analysis sf_engine)
