sf_layer(sf_study sf_run sf_config sf_io sf_analysis PkgConfig::CJSON)
