file(GLOB SF_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_executable(siloflow ${SF_CLI_SOURCES})
target_link_libraries(siloflow PRIVATE sf_paper sf_figures sf_study sf_run sf_config sf_io sf_measure sf_silo sf_analysis sf_engine)
set_target_properties(siloflow PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
