# The paper's studies, figures, Table I and report. The study files of studies/paper are
# compiled in, so the program reproduces the paper from anywhere.
sf_layer(sf_paper sf_figures sf_study sf_config sf_io sf_analysis PkgConfig::CJSON)
file(GLOB SF_PAPER_STUDY_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/studies/paper/*.ini
     ${PROJECT_SOURCE_DIR}/studies/paper/quick/*.ini)
set(SF_PAPER_EMBED ${CMAKE_CURRENT_BINARY_DIR}/paper_studies_data.c)
add_custom_command(OUTPUT ${SF_PAPER_EMBED}
  COMMAND ${CMAKE_COMMAND} -DOUT=${SF_PAPER_EMBED} -DSRC=${PROJECT_SOURCE_DIR}/studies/paper
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_studies.cmake
  DEPENDS ${SF_PAPER_STUDY_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_studies.cmake
  COMMENT "Embedding the paper's study files")
target_sources(sf_paper PRIVATE ${SF_PAPER_EMBED})

# The clogging paper's study files (studies/paper-clogging), likewise.
file(GLOB SF_CLOG_STUDY_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/studies/paper-clogging/*.ini
     ${PROJECT_SOURCE_DIR}/studies/paper-clogging/quick/*.ini)
set(SF_CLOG_EMBED ${CMAKE_CURRENT_BINARY_DIR}/clog_studies_data.c)
add_custom_command(OUTPUT ${SF_CLOG_EMBED}
  COMMAND ${CMAKE_COMMAND} -DOUT=${SF_CLOG_EMBED} -DSRC=${PROJECT_SOURCE_DIR}/studies/paper-clogging
          -DSYMBOL=sf_clog_study -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_studies.cmake
  DEPENDS ${SF_CLOG_STUDY_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed_studies.cmake
  COMMENT "Embedding the clogging paper's study files")
target_sources(sf_paper PRIVATE ${SF_CLOG_EMBED})
