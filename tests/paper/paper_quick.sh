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
"$siloflow" paper --quick --out "$dir/paper" -j 2
echo "first pass: $(( $(date +%s) - start )) s"
"$check" "$dir/paper"
badmode=$(find "$dir/paper" \( -type f ! -perm 0644 \) -o \( -type d ! -perm 0755 \))
if [ -n "$badmode" ]; then
  echo "FAIL: outputs that do not honour umask 022:"
  ls -l $badmode
  exit 1
fi
again=$("$siloflow" paper --quick --out "$dir/paper" -j 2)
echo "$again"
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
