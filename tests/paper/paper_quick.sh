#!/usr/bin/env bash
# `siloflow paper --quick` end to end: every figure a valid image, table1.csv readable, the
# report written; run again, it resumes and runs nothing.
# Usage: paper_quick.sh SILOFLOW CHECK_OUTPUTS
set -euo pipefail
siloflow=$1
check=$2
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
start=$(date +%s)
# Every output honours the umask: under 022, files 0644 and folders 0755.
umask 022
# Without a terminal (stderr is a file): steady progress lines of the sweeps' form, per study
# a first one, some in between and a last one with every run done (docs/cli.md, "Progress").
"$siloflow" paper --quick --out "$dir/paper" -j 2 --progress-every 2 2> "$dir/progress.log"
echo "first pass: $(( $(date +%s) - start )) s"
cat "$dir/progress.log"
line_re='^paper: study fig[0-9]: [0-9]+/[0-9]+ runs done, [0-9]+ clogged, [0-9]+ failed, [0-9]+ running, [0-9hms]+ elapsed, (about )?[0-9hms?]+ left$'
if grep -q $'[\r\033]' "$dir/progress.log" || grep -Evq "$line_re" "$dir/progress.log"; then
  echo "FAIL: stderr holds something else than progress lines without a terminal:"
  grep -Ev "$line_re" "$dir/progress.log" || true
  exit 1
fi
for study in fig1 fig2 fig3 fig7 fig8; do
  first=$(grep -E "^paper: study $study: " "$dir/progress.log" | sed -n 1p)
  last=$(grep -E "^paper: study $study: " "$dir/progress.log" | tail -n 1)
  n=$(echo "$last" | sed -E 's|^[^:]*: study [^:]*: ([0-9]+)/([0-9]+) .*|\1 \2|')
  case "$first" in *": 0/"*) ;; *) echo "FAIL: study $study: first line '$first'"; exit 1 ;; esac
  [ "${n% *}" = "${n#* }" ] && [[ "$last" == *" 0 running, "* ]] ||
    { echo "FAIL: study $study: last line '$last' does not have every run done"; exit 1; }
done
[ "$(grep -c '^paper: study fig2: ' "$dir/progress.log")" -ge 3 ] ||
  { echo "FAIL: no progress line between the first and the last of study fig2"; exit 1; }
"$check" "$dir/paper"
badmode=$(find "$dir/paper" \( -type f ! -perm 0644 \) -o \( -type d ! -perm 0755 \))
if [ -n "$badmode" ]; then
  echo "FAIL: outputs that do not honour umask 022:"
  ls -l $badmode
  exit 1
fi
again=$("$siloflow" paper --quick --out "$dir/paper" -j 2 --quiet 2> "$dir/quiet.log")
echo "$again"
[ ! -s "$dir/quiet.log" ] || { echo "FAIL: --quiet wrote to stderr:"; cat "$dir/quiet.log"; exit 1; }
if echo "$again" | grep -E '^study' | grep -vq ' (0 run now'; then
  echo "FAIL: the second pass ran runs again"
  exit 1
fi
# The quick Table I says, on stdout and in the report, that its numbers are not the paper's.
if ! echo "$again" | grep -q "they are not the paper's numbers"; then
  echo "FAIL: the quick paper's output does not say that its Table I is not the paper's"
  exit 1
fi
grep -q "they are not the paper's numbers" "$dir/paper/report.md" ||
  { echo "FAIL: report.md does not say that the quick Table I is not the paper's"; exit 1; }
# --draw-only on a study a sweep has not finished (a run not complete, no table.csv): the table
# is rebuilt from the complete runs and the figure's note says how many of the study's runs
# they are.
runs_in_table() {
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "runs") c = i; next }
           { s += $c } END { print s + 0 }' "$1"
}
before=$(runs_in_table "$dir/paper/fig3/table.csv")
total=$(ls "$dir/paper/fig3/runs" | wc -l)
one=$(ls "$dir/paper/fig3/runs" | sed -n 1p)
rm "$dir/paper/fig3/table.csv" "$dir/paper/fig3/runs/$one/summary.json"
drawn=$("$siloflow" paper --quick --out "$dir/paper" --draw-only)
echo "$drawn" | grep -A1 '^fig3 '
echo "$drawn" | grep -q "study fig3 unfinished: $((total - 1)) of its $total runs complete" ||
  { echo "FAIL: --draw-only does not say that study fig3 is unfinished"; exit 1; }
[ -f "$dir/paper/fig3/table.csv" ] || { echo "FAIL: fig3/table.csv was not rebuilt"; exit 1; }
after=$(runs_in_table "$dir/paper/fig3/table.csv")
[ "$after" -eq $((before - 1)) ] ||
  { echo "FAIL: the rebuilt fig3 table counts $after runs, expected $((before - 1))"; exit 1; }
