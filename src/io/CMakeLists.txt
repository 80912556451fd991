sf_layer(sf_io sf_silo sf_measure PkgConfig::CAIRO PkgConfig::CJSON)
