sf_layer(sf_analysis PkgConfig::GSL)
