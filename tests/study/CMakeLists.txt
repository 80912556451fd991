sf_test(test_study_file SOURCES test_study_file.c LIBS sf_study)
sf_test(test_sweep SOURCES test_sweep.c LIBS sf_study)
sf_test(test_beverloo SOURCES test_beverloo.c LIBS sf_analysis)

# End to end through the program: a real sweep killed with SIGKILL and resumed gives the table
# of an uninterrupted one; table and fit rebuild from the folders.
add_test(NAME study_sweep_resume
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/sweep_resume.sh $<TARGET_FILE:siloflow>
                 ${CMAKE_CURRENT_BINARY_DIR}/sweep_resume)
set_tests_properties(study_sweep_resume PROPERTIES TIMEOUT 180)

# A real single-node Slurm (Debian packages) runs a tiny study as a job array; skipped (77) when
# Slurm or munge is not installed or not usable here.
add_test(NAME study_slurm
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/slurm_sweep.sh $<TARGET_FILE:siloflow>
                 ${CMAKE_CURRENT_BINARY_DIR}/slurm_sweep)
set_tests_properties(study_slurm PROPERTIES LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT 300)

# SIGINT and SIGTERM to a sweep's (and a paper's) parent alone stop the workers at once; the
# folder then resumes to the table of an uninterrupted sweep.
add_test(NAME study_sweep_signal
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/sweep_signal.sh $<TARGET_FILE:siloflow>
                 ${CMAKE_CURRENT_BINARY_DIR}/sweep_signal)
set_tests_properties(study_sweep_signal PROPERTIES TIMEOUT 300)
