sf_test(test_paper SOURCES test_paper.c synth.c LIBS sf_paper)
# fontconfig (behind PLplot's and cairo's text) keeps its caches until exit.
set(SF_LSAN "LSAN_OPTIONS=suppressions=${PROJECT_SOURCE_DIR}/tests/lsan.supp:print_suppressions=0")
set_tests_properties(test_paper PROPERTIES ENVIRONMENT "${SF_LSAN}")

# The synthetic report, for the browser check.
add_executable(paper_make_report make_report.c synth.c)
target_include_directories(paper_make_report PRIVATE ${PROJECT_SOURCE_DIR}/include
                           ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(paper_make_report PRIVATE sf_paper)
add_test(NAME paper_report_browser
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report_browser.sh $<TARGET_FILE:paper_make_report>)
set_tests_properties(paper_report_browser PROPERTIES LABELS "browser" SKIP_RETURN_CODE 77
                     TIMEOUT 300)

# The whole paper, CI-sized: every figure a valid image, table1.csv readable.
add_executable(paper_check_outputs check_outputs.c)
target_include_directories(paper_check_outputs PRIVATE ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(paper_check_outputs PRIVATE sf_figures)
add_test(NAME paper_quick
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/paper_quick.sh $<TARGET_FILE:siloflow>
                 $<TARGET_FILE:paper_check_outputs>)
set_tests_properties(paper_quick PROPERTIES LABELS "paper" TIMEOUT 1800 ENVIRONMENT "${SF_LSAN}")

# siloflow run --movie, and its clear refusal without ffmpeg.
add_test(NAME paper_movie COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/movie.sh $<TARGET_FILE:siloflow>)
set_tests_properties(paper_movie PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 ENVIRONMENT "${SF_LSAN}")

# siloflow plot from a synthetic study, and its usage errors.
add_test(NAME paper_plot_cli
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/plot_cli.sh $<TARGET_FILE:siloflow>
                 $<TARGET_FILE:paper_make_report> $<TARGET_FILE:paper_check_outputs>)
set_tests_properties(paper_plot_cli PROPERTIES TIMEOUT 300 ENVIRONMENT "${SF_LSAN}")

# The clogging paper, CI-sized: fig1 ... fig9 and the report, then a resume that runs nothing.
add_test(NAME paper_clogging_quick
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/paper_clogging_quick.sh $<TARGET_FILE:siloflow>
                 $<TARGET_FILE:paper_check_outputs>)
set_tests_properties(paper_clogging_quick PROPERTIES LABELS "paper" TIMEOUT 1800
                     ENVIRONMENT "${SF_LSAN}")
