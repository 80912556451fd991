sf_layer(sf_config sf_io sf_silo sf_measure)
