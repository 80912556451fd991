sf_layer(sf_analysis sf_base PkgConfig::GSL)
