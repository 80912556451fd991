sf_layer(sf_config sf_silo sf_measure PkgConfig::INIH)
