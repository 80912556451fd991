# libFuzzer targets (clang only): cmake -S . -B build-fuzz -DCMAKE_C_COMPILER=clang
# -DSILOFLOW_FUZZ=ON; scripts/fuzz.sh builds and runs them. The whole build is instrumented
# (fuzzer-no-link, ASan, UBSan, set in the top CMakeLists.txt); the targets link libFuzzer.
foreach(t fuzz_config fuzz_study fuzz_summary)
  add_executable(${t} ${t}.c)
  target_link_options(${t} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_config PRIVATE sf_config)
target_link_libraries(fuzz_study PRIVATE sf_study sf_config)
target_link_libraries(fuzz_summary PRIVATE sf_io)
