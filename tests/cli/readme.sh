#!/usr/bin/env bash
# Every `build/siloflow` command of README.md, run as written from a folder laid out like the
# source tree, each checked for the result it promises: a flow rate (or, for a command the README
# marks as one that clogs, the clogged status), a configuration, a study table, a fit, the
# paper's Table I. The README's first example output block must be what the program prints now
# (but for the wall time). Smaller outputs where the real ones take minutes: the example study
# with 400 grains a run, other runs with 500 grains, the paper with --quick.
# Usage: readme.sh SILOFLOW SOURCE_DIR
set -euo pipefail
siloflow=$1
src=$2
readme="$src/README.md"
W=$(mktemp -d)
trap 'rm -rf "$W"' EXIT
fail() { echo "readme: FAIL: $*" >&2; exit 1; }

mkdir -p "$W/build"
ln -s "$siloflow" "$W/build/siloflow"
cp -r "$src/studies" "$W/studies"
# The example study, smaller: the same nine runs with 400 grains each.
sed -i '/^\[grains\]/a count = 400' "$W/studies/example.ini"
grep -q '^count = 400' "$W/studies/example.ini" || fail "studies/example.ini has no [grains] section"

# The commands: lines of the README's code blocks that call build/siloflow (a "$ " prompt and
# anything before the last "&&" dropped), each once, in order; "# ..." is the line's comment.
mapfile -t commands < <(awk '
  /^```/ { inblock = !inblock; next }
  inblock && /build\/siloflow / {
    line = $0
    sub(/^\$ /, "", line)
    n = split(line, parts, /&& /)
    line = parts[n]
    sub(/^[ \t]+/, "", line)
    if (!(line in seen)) { seen[line] = 1; print line }
  }' "$readme")
[ "${#commands[@]}" -ge 5 ] || fail "found only ${#commands[@]} siloflow commands in README.md"

ran=0
for line in "${commands[@]}"; do
  cmd=${line%%#*}
  cmd=${cmd%"${cmd##*[![:space:]]}"}
  comment=""
  [[ $line == *"#"* ]] && comment=${line#*#}
  sub=$(echo "$cmd" | awk '{print $2}')
  # Smaller where the result does not depend on the size: the paper CI-sized, runs other than
  # the first example (whose output the README shows) and the clog (which needs its pile) with
  # 500 grains.
  if [ "$sub" = paper ]; then
    cmd="$cmd --quick"
  elif [ "$sub" = run ] && [[ $cmd == *--out* ]] && [[ $comment != *clog* ]] &&
    [ "$cmd" != "build/siloflow run --out out/first" ]; then
    cmd="$cmd --set grains.count=500"
  fi
  echo "== $cmd"
  if ! (cd "$W" && bash -c "$cmd") >"$W/stdout" 2>"$W/stderr"; then
    cat "$W/stdout" "$W/stderr"
    fail "'$cmd' failed"
  fi
  out=$(cat "$W/stdout")
  [ "$cmd" = "build/siloflow run --out out/first" ] && cp "$W/stdout" "$W/first.txt"
  head -12 <<< "$out"
  case "$sub" in
    run)
      if [[ $cmd == *--print-config* ]]; then
        file=$(echo "$cmd" | sed -n 's/.*> *\([^ ]*\).*/\1/p')
        [ -n "$file" ] && grep -q '^\[grains\]' "$W/$file" && grep -q '^seed = ' "$W/$file" ||
          fail "'$cmd' did not write a configuration"
      elif [[ $comment == *clog* ]]; then
        grep -q '^clogged: ' <<< "$out" || fail "'$cmd' promises a clog; it printed: $out"
        grep -Eq '^  flow rate +(partial|not measured)' <<< "$out" ||
          fail "'$cmd' does not say what became of the flow rate"
      else
        grep -Eq '^  mass flow rate +Q += [0-9.e+-]+ \+/- [0-9.e+-]+ kg/s$' <<< "$out" ||
          fail "'$cmd' printed no flow rate: $out"
        grep -Eq '^  dimensionless .* = [0-9.e+-]+ \+/- [0-9.e+-]+$' <<< "$out" ||
          fail "'$cmd' printed no dimensionless rate"
      fi
      ;;
    sweep)
      grep -Eq '^sweep: 9 runs: 9 ran, 0 already complete, 0 failed' <<< "$out" ||
        fail "'$cmd': not the nine runs of the example study: $out"
      dir=$(echo "$cmd" | sed -n 's/.*--out \([^ ]*\).*/\1/p')
      [ "$(wc -l <"$W/$dir/table.csv")" -eq 4 ] || fail "'$cmd': table.csv has not 3 rows"
      ;;
    fit)
      grep -q '^Beverloo fits of ' <<< "$out" || fail "'$cmd' printed no table of fits"
      grep -Eq ' beverloo +[0-9]+  [0-9.]+ \+/- [0-9.]+  [0-9.-]+ \+/- [0-9.]+ ' <<< "$out" ||
        fail "'$cmd' printed no fitted C and k: $out"
      ;;
    paper)
      grep -q '^Table I' <<< "$out" || fail "'$cmd' printed no Table I"
      dir=$(echo "$cmd" | sed -n 's/.*--out \([^ ]*\).*/\1/p')
      for f in table1.csv report.html fig1.png fig8.png; do
        [ -s "$W/$dir/$f" ] || fail "'$cmd' wrote no $f"
      done
      ;;
    *)
      fail "README command '$cmd': this test does not know what it promises; add a check"
      ;;
  esac
  ran=$((ran + 1))
done

# The first example's output block is the program's output (the wall time aside).
block=$(awk '
  /^\$ build\/siloflow run --out out\/first$/ { on = 1; next }
  on && /^```/ { exit }
  on { print }' "$readme")
[ -n "$block" ] || fail "README.md has no output block after '\$ build/siloflow run --out out/first'"
[ -f "$W/first.txt" ] || fail "README.md has no command 'build/siloflow run --out out/first'"
actual=$(cat "$W/first.txt")
norm() { sed -E 's/, [0-9.]+ s wall$/, X s wall/'; }
if [ "$(echo "$block" | norm)" != "$(echo "$actual" | norm)" ]; then
  diff <(echo "$block" | norm) <(echo "$actual" | norm) || true
  fail "the README's first example output is not what 'build/siloflow run --out out/first' prints"
fi
echo "readme: $ran commands ran and gave what they promise; the first example's output matches"
