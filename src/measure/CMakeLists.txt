sf_layer(sf_measure sf_silo sf_engine sf_analysis)
