#!/usr/bin/env bash
# make test-slurm: `mimic batch --slurm` against a real single-node Slurm
# started here (munged, slurmctld, slurmd as root, localhost only, in a
# temporary folder, all stopped at the end). A 20-clip library (snoutx10k's
# clips onto an unrigged OBJ + joints copy of mrfixit) runs over 4 array
# tasks; one task is killed while it runs, the array is rerun, and every
# output must then equal, bitwise, a local `mimic batch` of the same jobs.
# Closes with "test-slurm: N passed, N failed".
set -u
cd "$(dirname "$0")/.."
root=$PWD
mimic=$root/build/mimic
clips=$root/.cache/cube2/usr/share/games/cube2/packages/models/snoutx10k
[ "$(id -u)" -eq 0 ] || { echo "test-slurm: needs root (it starts slurmctld and slurmd)"; exit 1; }
[ -x "$mimic" ] && [ -f "$clips/snoutx10k.iqm" ] || { echo "test-slurm: build mimic and fetch the data first"; exit 1; }

T=$(mktemp -d /tmp/mimic-slurm-XXXXXX)
chmod 700 "$T"
pass=0; fail=0
check() {  # check DESCRIPTION COMMAND...
  if "${@:2}"; then pass=$((pass + 1)); echo "ok   $1"; else fail=$((fail + 1)); echo "FAIL $1"; fi
}
cleanup() {
  exec 9>&- 2>/dev/null
  # Jobs first (their slurmstepd needs slurmd to finish), then the daemons.
  if [ -f "$T/slurmctld.pid" ]; then
    scancel --user=root 2>/dev/null
    for _ in $(seq 40); do [ -z "$(squeue -h -o %i 2>/dev/null)" ] && break; sleep 0.5; done
    scontrol shutdown 2>/dev/null
    for _ in $(seq 20); do kill -0 "$(cat "$T/slurmctld.pid" 2>/dev/null)" 2>/dev/null || break; sleep 0.5; done
  fi
  for f in slurmd slurmctld munged; do
    [ -f "$T/$f.pid" ] && kill "$(cat "$T/$f.pid")" 2>/dev/null
  done
  sleep 1
  for f in slurmd slurmctld munged; do
    [ -f "$T/$f.pid" ] && kill -9 "$(cat "$T/$f.pid")" 2>/dev/null
  done
  rm -rf "$T"
}
trap cleanup EXIT

free_port() { python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'; }

# --- munge and Slurm, localhost only -------------------------------------
mkdir -p "$T/munge" "$T/state" "$T/spool"
chmod 700 "$T/munge"
dd if=/dev/urandom of="$T/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$T/munge/munge.key"
munged --force --socket="$T/munge/sock" --key-file="$T/munge/munge.key" --pid-file="$T/munged.pid" \
  --log-file="$T/munged.log" --seed-file="$T/munge/seed" --origin=127.0.0.1 ||
  { echo "test-slurm: munged did not start"; cat "$T/munged.log"; exit 1; }
cport=$(free_port); dport=$(free_port)
export SLURM_CONF=$T/slurm.conf
cat > "$SLURM_CONF" <<EOF
ClusterName=mimictest
SlurmctldHost=localhost(127.0.0.1)
SlurmctldPort=$cport
SlurmdPort=$dport
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$T/munge/sock
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$T/state
SlurmdSpoolDir=$T/spool
SlurmctldPidFile=$T/slurmctld.pid
SlurmdPidFile=$T/slurmd.pid
SlurmctldLogFile=$T/slurmctld.log
SlurmdLogFile=$T/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MinJobAge=600
# 4 slots on this 2-core machine: every array task runs at once.
SlurmdParameters=config_overrides
NodeName=localhost NodeAddr=127.0.0.1 CPUs=4 State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -f "$SLURM_CONF" || { echo "test-slurm: slurmctld did not start"; cat "$T/slurmctld.log"; exit 1; }
slurmd -f "$SLURM_CONF" -N localhost || { echo "test-slurm: slurmd did not start"; cat "$T/slurmd.log"; exit 1; }
for _ in $(seq 60); do
  state=$(sinfo -h -n localhost -o %t 2>/dev/null)
  [ "$state" = idle ] && break
  sleep 1
done
check "the node is idle" [ "${state:-}" = idle ]
[ "${state:-}" = idle ] || { tail -20 "$T/slurmctld.log" "$T/slurmd.log"; exit 1; }

# --- the library: 20 clips, a local run and a Slurm run of the same jobs --
"$mimic" convert /usr/share/assimp/models/IQM/mrfixit.iqm "$T/mrfixit.obj"
"$mimic" convert /usr/share/assimp/models/IQM/mrfixit.iqm "$T/mrfixit.joints.json"
for side in local slurm; do
  mkdir -p "$T/$side"
  { echo "source,anim,target,target_joints,output"
    ls "$clips"/*.md5anim.iqm | head -n 20 | while read -r f; do
      echo "$clips/snoutx10k.iqm,$f,../mrfixit.obj,../mrfixit.joints.json,out/$(basename "$f" .md5anim.iqm).pc2"
    done; } > "$T/$side/lib.csv"
done
"$mimic" batch "$T/local/lib.csv" --jobs 2 --cache "$T/cache" --quiet
check "local batch: 20 outputs" [ "$(ls "$T/local/out" | wc -l)" -eq 20 ]

# The array's tasks all wait on the cached weights' lock while the test
# holds it: task 2 is surely killed mid-run, before it wrote anything.
lock=$(ls "$T"/cache/*.lock | head -n 1)
exec 9>>"$lock"
flock 9
wait_job() {  # wait_job ID: until no task of the array is pending or running
  for _ in $(seq 300); do
    [ -z "$(squeue -h -j "$1" -o %i 2>/dev/null)" ] && return 0
    sleep 0.5
  done
  return 1
}
job=$("$mimic" batch "$T/slurm/lib.csv" --slurm --array 4 --cache "$T/cache" --quiet)
check "sbatch took the array ($job)" [ -n "$job" ]
for _ in $(seq 120); do
  [ "$(squeue -h -j "$job" -t R -o %i | wc -l)" -eq 4 ] && break
  sleep 0.5
done
check "4 array tasks running" [ "$(squeue -h -j "$job" -t R -o %i | wc -l)" -eq 4 ]
scancel "${job}_2"
for _ in $(seq 60); do
  squeue -h -j "${job}_2" -t R,CG -o %i | grep -q . || break
  sleep 0.5
done
flock -u 9
exec 9>&-
check "the array finishes" wait_job "$job"
n=$(ls "$T/slurm/out" 2>/dev/null | wc -l)
check "the killed task left its 5 outputs undone ($n of 20)" [ "$n" -eq 15 ]
check "task 2 is recorded as cancelled" bash -c "scontrol show job ${job}_2 | grep -q 'JobState=CANCELLED'"

job2=$("$mimic" batch "$T/slurm/lib.csv" --slurm --array 4 --cache "$T/cache" --quiet)
check "the rerun array finishes" wait_job "$job2"
check "rerun: 20 outputs" [ "$(ls "$T/slurm/out" | wc -l)" -eq 20 ]
same=0
for f in "$T"/local/out/*.pc2; do cmp -s "$f" "$T/slurm/out/$(basename "$f")" && same=$((same + 1)); done
check "every Slurm output equals the local one bitwise ($same of 20)" [ "$same" -eq 20 ]
check "rerun tasks skipped the 15 finished outputs" \
  [ "$(grep -c " skipped $T/slurm/lib.csv" "$T/cache/batch.log")" -eq 15 ]
check "no task failed" bash -c "! grep -q ' failed ' '$T/cache/batch.log'"
[ "$fail" -ne 0 ] && { tail -n 30 "$T/cache/batch.log" "$T"/cache/slurm-*.out "$T/slurmctld.log" 2>/dev/null | tail -n 80; }
echo "test-slurm: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
