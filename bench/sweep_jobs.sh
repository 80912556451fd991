#!/bin/sh
# Wall time of one small study with -j 1 against -j 2 (and more if asked): the speed-up the
# sweep's worker processes give. Alternates the settings, REPEATS times each, and reports the
# median wall time of each and their ratio. The machine's load average is printed too, since
# other work on the cores changes the figures.
# Usage: bench/sweep_jobs.sh SILOFLOW [REPEATS (3)] [JOBS (2)]
set -eu
SF=$(readlink -f "$1")
R=${2:-3}
J=${3:-2}
W=$(mktemp -d /tmp/siloflow-sweep-jobs.XXXXXX)
trap 'rm -rf "$W"' EXIT
cat >"$W/study.ini" <<'INI'
[silo]
width = 10
height = 120
aperture = 5, 6
[grains]
count = 400
[output]
snapshots = false
[sweep]
realizations = 6
INI
now() { date +%s.%N; }
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
: >"$W/t1"; : >"$W/tj"
for i in $(seq "$R"); do
  for j in 1 "$J"; do
    rm -rf "$W/out"
    t0=$(now)
    "$SF" sweep "$W/study.ini" --out "$W/out" -j "$j" --quiet
    t1=$(now)
    dt=$(echo "$t1 $t0" | awk '{printf "%.3f", $1 - $2}')
    echo "repeat $i  -j $j  wall $dt s"
    if [ "$j" = 1 ]; then echo "$dt" >>"$W/t1"; else echo "$dt" >>"$W/tj"; fi
  done
done
m1=$(median <"$W/t1")
mj=$(median <"$W/tj")
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
echo "median wall: -j 1 $m1 s, -j $J $mj s, ratio $(echo "$mj $m1" | awk '{printf "%.3f", $1 / $2}')"
