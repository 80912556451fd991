#!/bin/sh
# SIGINT or SIGTERM sent to a sweep's parent process alone (as `kill PID`, nohup or a batch
# system's TERM do; Ctrl-C reaches the whole foreground group) stops its workers at once: the
# sweep exits 130 or 143, no worker outlives it, the runs in flight are not complete (no
# summary.json, no error.txt), and the same command then finishes the study with the table of
# an uninterrupted sweep. The same for `siloflow paper`, whose studies are sweeps.
# Usage: sweep_signal.sh SILOFLOW WORKDIR
set -eu
SF=$1
W=$2
rm -rf "$W"
mkdir -p "$W"
# Two packing groups of five apertures: each worker runs five runs one after the other, so a
# sweep that only stopped launching would finish up to ten runs after the signal.
cat >"$W/study.ini" <<'INI'
[silo]
width = 10
height = 40
aperture = 4, 5, 6, 7, 8
[grains]
count = 200
[output]
snapshots = false
[sweep]
realizations = 2
base_seed = 3
INI
total=10
jobs=2
pg=""
cleanup() { [ -n "$pg" ] && kill -9 -"$pg" 2>/dev/null || true; }
trap cleanup EXIT
fail() { echo "sweep_signal: FAIL: $*" >&2; exit 1; }
complete() { ls "$1"/runs/*/summary.json "$1"/*/runs/*/summary.json 2>/dev/null | wc -l; }
# Processes left in process group $1 (zombies included: they too would be unreaped workers).
survivors() { ps -e -o pgid=,pid=,stat=,args= | awk -v g="$1" '$1 == g' ; }

# Starts "$@" leading its own process group, waits for the first complete run, sends $SIG to
# the leader alone, and checks the exit status and that nothing of the group survives.
# Sets done_before and done_after (complete runs under $out when signalled and after).
signal_one() {
  out=$1 sig=$2 want=$3
  shift 3
  setsid "$@" >"$out.stdout" 2>"$out.stderr" &
  pid=$!
  pg=$pid
  i=0
  while [ "$(complete "$out")" -lt 1 ]; do
    i=$((i + 1))
    [ $i -lt 1200 ] || fail "$out: no complete run after 120 s: $(cat "$out.stderr")"
    sleep 0.1
  done
  done_before=$(complete "$out")
  kill -"$sig" "$pid"
  rc=0
  wait "$pid" || rc=$?
  left=$(survivors "$pg")
  pg=""
  [ -z "$left" ] || fail "$out: processes outlived the sweep after SIG$sig:
$left"
  [ "$rc" = "$want" ] || fail "$out: exit status $rc after SIG$sig, expected $want: $(cat "$out.stderr")"
  done_after=$(complete "$out")
  echo "SIG$sig: $done_before complete when signalled, $done_after at the exit (status $rc)"
  # Each worker may at most finish the run it was ending when the signal came.
  [ $((done_after - done_before)) -le $jobs ] ||
    fail "$out: $((done_after - done_before)) runs completed after SIG$sig: the workers went on"
}

for sig in INT TERM; do
  [ $sig = INT ] && want=130 || want=143
  out=$W/stopped_$sig
  signal_one "$out" $sig $want "$SF" sweep "$W/study.ini" --out "$out" -j $jobs --progress-every 0.2
  [ "$done_after" -lt $total ] || fail "every run finished before SIG$sig: make the study longer"
  grep -q "^siloflow sweep: SIG$sig: stopped with $done_after of $total run(s) done" "$out.stderr" ||
    fail "no account of the stop on stderr: $(cat "$out.stderr")"
  grep -q "^sweep: $total runs: $done_after ran, 0 already complete, 0 failed" "$out.stdout" ||
    fail "no summary of what was done on stdout: $(cat "$out.stdout")"
  grep -q "runs done, .*, 0 running, stopped, " "$out.stderr" || fail "no last progress line: $(cat "$out.stderr")"
  # A run without summary.json is not complete, and a stopped run is not a failed one.
  ! ls "$out"/runs/*/error.txt >/dev/null 2>&1 || fail "a stopped run was recorded as failed"
  "$SF" sweep "$W/study.ini" --out "$out" -j $jobs >"$out.resume" 2>&1 || fail "resume: $(cat "$out.resume")"
  grep -q " $done_after already complete" "$out.resume" || fail "resume did not skip the $done_after complete runs: $(cat "$out.resume")"
  [ "$(complete "$out")" = $total ] || fail "the resumed sweep is missing runs"
done
"$SF" sweep "$W/study.ini" --out "$W/whole" -j $jobs --quiet || fail "uninterrupted sweep"
cmp "$W/stopped_INT/table.csv" "$W/whole/table.csv" || fail "tables differ (SIGINT)"
cmp "$W/stopped_TERM/table.csv" "$W/whole/table.csv" || fail "tables differ (SIGTERM)"

# The paper: stopped in its first study, it says what it did, draws nothing, exits 143.
signal_one "$W/paper" TERM 143 "$SF" paper --quick --out "$W/paper" -j $jobs --progress-every 0.2
grep -q "^study .* run now, 0 already done, 0 failed, .*, stopped$" "$W/paper.stdout" ||
  fail "paper: no line of what the stopped study did: $(cat "$W/paper.stdout")"
grep -q "^siloflow paper: SIGTERM: study .* stopped with " "$W/paper.stderr" ||
  fail "paper: no account of the stop: $(cat "$W/paper.stderr")"
! ls "$W"/paper/fig*.png >/dev/null 2>&1 || fail "paper: drew figures after the stop"
echo "sweep_signal: OK"
