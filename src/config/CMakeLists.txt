sf_layer(sf_config sf_silo PkgConfig::INIH)
