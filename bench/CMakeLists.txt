add_executable(siloflow-bench siloflow_bench.c)
target_link_libraries(siloflow-bench PRIVATE sf_measure sf_silo sf_analysis sf_engine)
set_target_properties(siloflow-bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
