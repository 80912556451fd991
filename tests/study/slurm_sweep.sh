#!/bin/sh
# A tiny study through a real single-node Slurm cluster (Debian's slurmctld, slurmd, munge):
# `siloflow sweep --slurm --submit` makes and submits a job array, and the table its tasks leave
# must equal the one the local runner makes. Starts its own munged (private socket), slurmctld
# and slurmd on private ports, and stops exactly those at the end.
# Usage: slurm_sweep.sh SILOFLOW WORKDIR. Exit 77 (skipped) when Slurm cannot run here.
set -eu
SF=$1
W=$2

skip() { echo "slurm_sweep: SKIP: $*"; exit 77; }
fail() { echo "slurm_sweep: FAIL: $*" >&2; exit 1; }

for p in slurmctld slurmd munged; do
  [ -x "/usr/sbin/$p" ] || skip "/usr/sbin/$p is not installed (scripts/setup.sh --slurm installs slurmctld slurmd slurm-client munge)"
done
for p in sbatch squeue sinfo scontrol runuser flock; do
  command -v "$p" >/dev/null 2>&1 || skip "$p is not installed (scripts/setup.sh --slurm)"
done
[ "$(id -u)" = 0 ] || skip "needs root (slurmd and munged run as their users)"
[ -r /etc/munge/munge.key ] || skip "/etc/munge/munge.key is missing (the munge package makes it)"
id munge >/dev/null 2>&1 || skip "no munge user"

# One such cluster at a time on this machine (several build trees may run their tests at once).
exec 9>/tmp/siloflow-slurm-test.lock
flock -w 600 9 || skip "another Slurm test held the lock for 10 minutes"

SF=$(readlink -f "$SF")
rm -rf "$W"
mkdir -p "$W/state" "$W/spool" "$W/munge"
W=$(readlink -f "$W")
chown munge:munge "$W/munge"
chmod 0755 "$W/munge"

munged_pid=""
ctld_pid=""
slurmd_pid=""
stop_all() {
  set +e
  if [ -n "$ctld_pid" ]; then
    SLURM_CONF="$W/slurm.conf" scontrol shutdown >/dev/null 2>&1
    i=0
    while [ $i -lt 50 ] && { kill -0 "$ctld_pid" 2>/dev/null || { [ -n "$slurmd_pid" ] && kill -0 "$slurmd_pid" 2>/dev/null; }; }; do
      sleep 0.1
      i=$((i + 1))
    done
  fi
  for p in $slurmd_pid $ctld_pid; do
    kill -0 "$p" 2>/dev/null && kill -9 "$p" 2>/dev/null
  done
  if [ -f "$W/munge/munged.pid" ]; then
    munged_pid=$(cat "$W/munge/munged.pid")
  fi
  [ -n "$munged_pid" ] && kill "$munged_pid" 2>/dev/null
  return 0
}
trap stop_all EXIT
trap 'exit 1' INT TERM

# munged on a socket of its own, so a system munged (if any) is left alone.
runuser -u munge -- /usr/sbin/munged --socket="$W/munge/munge.socket" \
  --pid-file="$W/munge/munged.pid" --log-file="$W/munge/munged.log" \
  --seed-file="$W/munge/munged.seed" --key-file=/etc/munge/munge.key ||
  fail "munged did not start: $(cat "$W/munge/munged.log" 2>/dev/null)"
i=0
until [ -S "$W/munge/munge.socket" ]; do
  i=$((i + 1)); [ $i -lt 100 ] || fail "munged made no socket"; sleep 0.05
done
munged_pid=$(cat "$W/munge/munged.pid")

cpus=$(nproc)
[ "$cpus" -ge 2 ] || cpus=2
cat >"$W/slurm.conf" <<EOF
ClusterName=siloflowtest
SlurmctldHost=localhost
SlurmctldPort=16917
SlurmdPort=16918
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$W/munge/munge.socket
StateSaveLocation=$W/state
SlurmdSpoolDir=$W/spool/%n
SlurmctldPidFile=$W/slurmctld.pid
SlurmdPidFile=$W/slurmd-%n.pid
SlurmctldLogFile=$W/slurmctld.log
SlurmdLogFile=$W/slurmd-%n.log
MailProg=/bin/true
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SwitchType=switch/none
SchedulerType=sched/backfill
SchedulerParameters=batch_sched_delay=0
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/filetxt
JobCompLoc=$W/jobcomp.txt
MaxArraySize=100001
MaxJobCount=200000
NodeName=localhost NodeAddr=127.0.0.1 CPUs=$cpus Sockets=1 CoresPerSocket=$cpus ThreadsPerCore=1 RealMemory=1 State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$W/slurm.conf"

/usr/sbin/slurmctld -D -i >"$W/slurmctld.out" 2>&1 &
ctld_pid=$!
/usr/sbin/slurmd -D -N localhost >"$W/slurmd.out" 2>&1 &
slurmd_pid=$!
i=0
until [ "$(sinfo -h -N -t idle -o %N 2>/dev/null | wc -l)" = 1 ]; do
  i=$((i + 1))
  if [ $i -ge 300 ]; then
    fail "the node never became idle: $(tail -5 "$W/slurmctld.log" "$W"/slurmd-*.log 2>/dev/null)"
  fi
  kill -0 "$ctld_pid" 2>/dev/null || fail "slurmctld exited: $(tail -5 "$W/slurmctld.out" "$W/slurmctld.log" 2>/dev/null)"
  kill -0 "$slurmd_pid" 2>/dev/null || fail "slurmd exited: $(tail -5 "$W/slurmd.out" 2>/dev/null)"
  sleep 0.1
done
echo "slurm_sweep: cluster up"

cat >"$W/study.ini" <<'INI'
[silo]
width = 8
height = 30
aperture = 4, 5
[grains]
count = 120
[output]
snapshots = false
[sweep]
realizations = 3
base_seed = 21
INI

"$SF" sweep "$W/study.ini" --out "$W/local" -j 2 --quiet || fail "local sweep"
"$SF" sweep "$W/study.ini" --out "$W/cluster" --slurm --tasks 3 --submit >"$W/submit.out" 2>&1 ||
  fail "submit: $(cat "$W/submit.out")"
cat "$W/submit.out"
job=$(sed -n 's/^submitted job \([0-9][0-9]*\).*/\1/p' "$W/submit.out")
[ -n "$job" ] || fail "no job id in: $(cat "$W/submit.out")"
i=0
while [ -n "$(squeue -h -j "$job" 2>/dev/null)" ]; do
  i=$((i + 1)); [ $i -lt 1200 ] || fail "job $job still queued after 120 s"; sleep 0.1
done
# Every task of the array completed with exit code 0.
tasks_ok=$(grep -c "JobState=COMPLETED.*ExitCode=0:0" "$W/jobcomp.txt" 2>/dev/null || true)
[ "$tasks_ok" = 3 ] || fail "expected 3 completed tasks, jobcomp says: $(cat "$W/jobcomp.txt" 2>/dev/null); logs: $(cat "$W"/cluster/slurm/task-*.log 2>/dev/null)"

cmp "$W/local/table.csv" "$W/cluster/table.csv" || fail "the job array's table differs from the local one"
"$SF" table "$W/cluster" >/dev/null || fail "siloflow table"
cmp "$W/local/table.csv" "$W/cluster/table.csv" || fail "the rebuilt table differs from the local one"
cat "$W/cluster/table.csv"
echo "slurm_sweep: OK (job $job, 3 array tasks, $(ls "$W/cluster/runs" | wc -l) runs)"
