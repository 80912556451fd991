sf_layer(sf_silo sf_engine sf_analysis)
