#!/usr/bin/env bash
# `siloflow paper clogging --quick` end to end: fig1 ... fig9 valid, non-trivial images with
# their PDFs, the report with the runs, avalanches and seeds of every figure, stdout and the
# report saying that the numbers are not the paper's; run again, it resumes and runs nothing.
# Usage: paper_clogging_quick.sh SILOFLOW CHECK_OUTPUTS
set -euo pipefail
siloflow=$1
check=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
start=$(date +%s)
umask 022
first=$("$siloflow" paper clogging --quick --out "$dir/paper" -j 2 --quiet)
echo "$first"
echo "first pass: $(( $(date +%s) - start )) s"
"$check" --clogging "$dir/paper"
for s in local global apothem; do
  [ -f "$dir/paper/studies/$s.ini" ] || { echo "FAIL: studies/$s.ini not written"; exit 1; }
  [ -f "$dir/paper/$s/table.csv" ] || { echo "FAIL: $s/table.csv not written"; exit 1; }
done
badmode=$(find "$dir/paper" \( -type f ! -perm 0644 \) -o \( -type d ! -perm 0755 \))
if [ -n "$badmode" ]; then
  echo "FAIL: outputs that do not honour umask 022:"
  ls -l $badmode
  exit 1
fi
# Every study ran all its runs and none failed.
if echo "$first" | grep -E '^study' | grep -vq ' 0 failed'; then
  echo "FAIL: some runs failed"
  exit 1
fi
again=$("$siloflow" paper clogging --quick --out "$dir/paper" -j 2 --quiet)
if echo "$again" | grep -E '^study' | grep -vq ' (0 run now'; then
  echo "$again"
  echo "FAIL: the second pass ran runs again"
  exit 1
fi
for where in stdout report; do
  if [ $where = stdout ]; then text=$again; else text=$(cat "$dir/paper/report.md"); fi
  echo "$text" | grep -q "their numbers are not the paper's" ||
    { echo "FAIL: $where does not say that the quick numbers are not the paper's"; exit 1; }
done
# A folder holding a run of another configuration (here: one run's config.ini edited) is
# refused: nothing drawn, exit 2, the report untouched, and the study file the folder had
# (edited too) kept, not replaced by the built-in text.
run_cfg=$(ls -d "$dir"/paper/local/runs/*/ | head -n 1)config.ini
sed -i 's/^clogs = .*/clogs = 7/' "$run_cfg"
printf '; edited\n' >> "$dir/paper/studies/local.ini"
study_before=$(md5sum < "$dir/paper/studies/local.ini")
report_before=$(md5sum < "$dir/paper/report.md")
set +e
refused=$("$siloflow" paper clogging --quick --out "$dir/paper" -j 2 --quiet 2>&1)
rc=$?
set -e
[ $rc -eq 2 ] || { echo "$refused"; echo "FAIL: a conflicting folder gave exit $rc, not 2"; exit 1; }
grep -q 'holds a complete run of another configuration' <<< "$refused" &&
  grep -q 'nothing drawn' <<< "$refused" ||
  { echo "$refused"; echo "FAIL: the refusal does not say what and that nothing was drawn"; exit 1; }
[ "$(md5sum < "$dir/paper/report.md")" = "$report_before" ] ||
  { echo "FAIL: the report was redrawn after a refusal"; exit 1; }
[ "$(md5sum < "$dir/paper/studies/local.ini")" = "$study_before" ] ||
  { echo "FAIL: the folder's study file was replaced although the sweep refused"; exit 1; }

# The flow-rate paper's options still apply: a bad one is a usage error.
set +e
"$siloflow" paper clogging --out "$dir/x" --frobnicate 2>/dev/null
rc=$?
set -e
[ $rc -eq 2 ] || { echo "FAIL: a bad option gave exit $rc, not 2"; exit 1; }
echo "paper clogging --quick: ok"
