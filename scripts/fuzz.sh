#!/usr/bin/env bash
# Builds the libFuzzer targets of fuzz/ with clang, ASan and UBSan (in build-fuzz/) and runs each
# for a while from its seed corpus with its dictionary (fuzz/ini.dict, fuzz/summary.dict).
#   scripts/fuzz.sh [SECONDS_PER_TARGET]     (default 25)
# Skipped (status 0, a note on stderr) when clang or its libFuzzer runtime is missing. New
# inputs found go to build-fuzz/corpus/, never into the repository's seed corpus; a crash leaves
# its input in build-fuzz/ and makes the script fail.
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-25}
case "$secs" in ''|*[!0-9]*) echo "fuzz.sh: SECONDS must be a whole number, got '$secs'" >&2; exit 2 ;; esac
cc=$(command -v clang || command -v clang-14 || true)
if [ -z "$cc" ]; then
  echo "fuzz.sh: clang not found; fuzzing skipped (apt-get install clang libclang-rt-14-dev)" >&2
  exit 0
fi
if ! echo 'int LLVMFuzzerTestOneInput(const char *d, unsigned long n) { (void)d; (void)n; return 0; }' |
     "$cc" -x c -fsanitize=fuzzer,address,undefined -o /tmp/sf_fuzz_probe.$$ - 2>/dev/null; then
  echo "fuzz.sh: $cc has no libFuzzer runtime; fuzzing skipped (apt-get install libclang-rt-14-dev)" >&2
  exit 0
fi
rm -f /tmp/sf_fuzz_probe.$$
mkdir -p build-fuzz
log=build-fuzz/build.log
cmake -S . -B build-fuzz -DCMAKE_C_COMPILER="$cc" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DSILOFLOW_FUZZ=ON -DSILOFLOW_WITH_BOX2D=OFF > "$log" 2>&1 || { cat "$log" >&2; exit 1; }
cmake --build build-fuzz -j2 --target fuzz_config fuzz_study fuzz_summary >> "$log" 2>&1 ||
  { tail -40 "$log" >&2; exit 1; }
export ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
for t in config study summary; do
  work=build-fuzz/corpus/$t
  mkdir -p "$work"
  # The study target also checks the configuration loader against the study parser, so it
  # starts from both seed corpora.
  seeds=(fuzz/corpus/$t)
  [ "$t" = study ] && seeds+=(fuzz/corpus/config)
  dict=../fuzz/ini.dict
  [ "$t" = summary ] && dict=../fuzz/summary.dict
  echo "fuzz.sh: fuzz_$t for ${secs} s"
  if ! (cd build-fuzz && ./fuzz/fuzz_$t -max_total_time="$secs" -max_len=4096 -timeout=20 \
          -rss_limit_mb=2048 -dict="$dict" -print_final_stats=1 \
          "corpus/$t" "${seeds[@]/#/../}" > "fuzz_$t.log" 2>&1); then
    tail -60 "build-fuzz/fuzz_$t.log" >&2
    echo "fuzz.sh: fuzz_$t found a failure (input saved in build-fuzz/)" >&2
    exit 1
  fi
  grep -E "^stat::(number_of_executed_units|peak_rss_mb)|^Done" "build-fuzz/fuzz_$t.log" || true
done
