#!/usr/bin/env bash
# `siloflow plot`: every item from a synthetic study folder, with the report; bad items and
# missing options are usage errors (exit 2) with a useful message.
# Usage: plot_cli.sh SILOFLOW MAKE_REPORT CHECK_OUTPUTS
set -euo pipefail
siloflow=$1
make_report=$2
check=$3
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
"$make_report" "$dir/synth"   # writes the synthetic study to $dir/synth/study
"$siloflow" plot all --study "$dir/synth/study" --out "$dir/plot" --report
"$check" "$dir/plot"
"$siloflow" plot fig3 --study "$dir/synth/study" --out "$dir/svg" --format svg
head -c 200 "$dir/svg/fig3.svg" | grep -q "<svg" || { echo "FAIL: fig3.svg is not SVG"; exit 1; }
[ ! -e "$dir/svg/fig3.png" ] || { echo "FAIL: --format svg also wrote a PNG"; exit 1; }

expect_usage() {
  set +e
  "$siloflow" "$@" > "$dir/out.log" 2>&1
  local rc=$?
  set -e
  cat "$dir/out.log"
  [ "$rc" = 2 ] || { echo "FAIL: 'siloflow $*' exited $rc, 2 expected"; exit 1; }
}
expect_usage plot fig22 --study "$dir/synth/study" --out "$dir/x"
grep -q "fig2" "$dir/out.log" || { echo "FAIL: no suggestion for fig22"; exit 1; }
expect_usage plot fig2 --out "$dir/x"
expect_usage plot fig2 --study "$dir/synth/study" --out "$dir/x" --format gif
expect_usage paper --out "$dir/x" -j 0
# A study folder that holds nothing for the item: it fails (exit 1) and says why.
mkdir -p "$dir/empty"
set +e
"$siloflow" plot fig2 --study "$dir/empty" --out "$dir/x" > "$dir/out.log" 2>&1
rc=$?
set -e
cat "$dir/out.log"
[ "$rc" = 1 ] || { echo "FAIL: an empty study folder gave exit $rc, 1 expected"; exit 1; }
echo "1 passed, 0 failed"
