if(NOT PLPLOT_FOUND)
  message(FATAL_ERROR "PLplot not found: figures need libplplot-dev and plplot-driver-cairo")
endif()
sf_layer(sf_figures sf_io sf_analysis PkgConfig::PLPLOT PkgConfig::CAIRO)
