#!/bin/sh
# A real sweep killed with SIGKILL (its whole process group) part-way, then resumed with the same
# command, gives exactly the table of an uninterrupted sweep; `siloflow table` rebuilds it and
# `siloflow fit` reads it. Usage: sweep_resume.sh SILOFLOW WORKDIR
set -eu
SF=$1
W=$2
rm -rf "$W"
mkdir -p "$W"
cat >"$W/study.ini" <<'INI'
[silo]
width = 8
height = 40
aperture = 4, 5, 6
[grains]
count = 200
[output]
snapshots = false
[sweep]
realizations = 4
base_seed = 3
INI
total=12
pg=""
cleanup() { [ -n "$pg" ] && kill -9 -"$pg" 2>/dev/null || true; }
trap cleanup EXIT
fail() { echo "sweep_resume: FAIL: $*" >&2; exit 1; }
complete() { ls "$1"/runs/*/summary.json 2>/dev/null | wc -l; }

# The sweep leads its own process group (setsid), so one kill reaches it and its workers.
setsid "$SF" sweep "$W/study.ini" --out "$W/killed" -j 2 --quiet >"$W/killed.log" 2>&1 &
pid=$!
sleep 0.2
pg=$(ps -o pgid= -p "$pid" | tr -d ' ')
[ "$pg" = "$pid" ] || fail "the sweep does not lead its process group (pgid '$pg', pid $pid)"
i=0
while [ "$(complete "$W/killed")" -lt 3 ]; do
  i=$((i + 1))
  [ $i -lt 600 ] || fail "no 3 complete runs after 60 s"
  sleep 0.1
done
kill -9 -"$pg"
pg=""
wait "$pid" 2>/dev/null || true
done_at_kill=$(complete "$W/killed")
echo "killed with $done_at_kill of $total runs complete"
[ "$done_at_kill" -lt "$total" ] || fail "every run finished before the kill: make the study longer"
# A killed run leaves no summary.json, only partial folders without one.
ls -d "$W"/killed/runs/* | wc -l

"$SF" sweep "$W/study.ini" --out "$W/killed" -j 2 >"$W/resumed.log" 2>&1 || fail "resume: $(cat "$W/resumed.log")"
grep -q "already complete" "$W/resumed.log" || fail "resume skipped nothing: $(cat "$W/resumed.log")"
grep -q " $done_at_kill already complete" "$W/resumed.log" || fail "resume did not skip the $done_at_kill complete runs: $(cat "$W/resumed.log")"
"$SF" sweep "$W/study.ini" --out "$W/whole" -j 2 --quiet || fail "uninterrupted sweep"
[ "$(complete "$W/killed")" = $total ] || fail "resumed sweep is missing runs"
cmp "$W/killed/table.csv" "$W/whole/table.csv" || fail "tables differ"
cat "$W/whole/table.csv"

# Rebuilding the table from the folders gives the same file.
cp "$W/whole/table.csv" "$W/table.orig"
rm "$W/whole/table.csv"
"$SF" table "$W/whole" >/dev/null
cmp "$W/whole/table.csv" "$W/table.orig" || fail "siloflow table differs"
"$SF" fit "$W/whole/table.csv" --out "$W/fit.csv" >/dev/null || fail "fit"
head -1 "$W/fit.csv" | grep -q "^shape,size_match,friction,model,points,apertures,C,C_stderr,k,k_stderr," || fail "fit header: $(head -1 "$W/fit.csv")"
[ "$(wc -l <"$W/fit.csv")" = 3 ] || fail "fit: expected a row per model"
echo "sweep_resume: OK"
