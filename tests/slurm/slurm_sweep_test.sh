#!/bin/bash
# scripts/slurm/sweep.sbatch on a real single-node Slurm that this test
# starts itself, as root: a munge key and a slurm.conf in a temporary
# folder, munged, slurmctld and slurmd on this machine (Debian's munge,
# slurmctld and slurmd). It submits the sweep tests/sweeps/tilt.yaml as 3
# shards, waits for the merge job, compares the merged folder with the
# unsharded sweep byte for byte, and stops the daemons it started. Without
# Slurm or munge it fails.
#   slurm_sweep_test.sh TESTBENCH SOURCE_DIR
set -euo pipefail
testbench=$(realpath "$1")
src=$(realpath "$2")

fail() { echo "slurm test: FAIL: $*" >&2; exit 1; }
for p in munged slurmctld slurmd sbatch squeue scontrol sinfo; do
  command -v "$p" >/dev/null || fail "'$p' not found: install Debian's munge, slurmctld, slurmd and slurm-client"
done
[ "$(id -u)" = 0 ] || fail "must run as root (the daemons run as root here)"

tmp=$(mktemp -d /tmp/slurm-test.XXXXXX)
chmod 700 "$tmp"
pids=()
cleanup() {
  local status=$?
  for f in "$tmp"/slurmd.pid "$tmp"/slurmctld.pid "$tmp"/munged.pid; do
    [ -s "$f" ] && kill "$(cat "$f")" 2>/dev/null || true
  done
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  sleep 1
  if [ $status -ne 0 ]; then
    for log in "$tmp"/*.log "$tmp"/out.logs/*; do [ -f "$log" ] && { echo "== $log"; tail -20 "$log"; }; done
  fi
  rm -rf "$tmp"
  exit $status
}
trap cleanup EXIT

# munge: a key of our own and a socket in the folder.
dd if=/dev/urandom of="$tmp/munge.key" bs=1024 count=1 status=none
chmod 400 "$tmp/munge.key"
mkdir -m 700 "$tmp/munge"
munged --force --key-file="$tmp/munge.key" --socket="$tmp/munge/munge.socket" --pid-file="$tmp/munged.pid" \
  --log-file="$tmp/munged.log" --seed-file="$tmp/munge/seed" || fail "munged did not start"
for _ in $(seq 50); do [ -S "$tmp/munge/munge.socket" ] && break; sleep 0.1; done
[ -S "$tmp/munge/munge.socket" ] || fail "munged made no socket"

# Two free ports for the controller and the node daemon.
read -r ctld_port slurmd_port < <(python3 -c '
import socket
s=[socket.socket() for _ in range(2)]
[x.bind(("127.0.0.1",0)) for x in s]
print(*[x.getsockname()[1] for x in s])')
node=$(hostname -s)
mkdir -p "$tmp/state" "$tmp/spool"
cat > "$tmp/slurm.conf" <<CONF
ClusterName=testbench
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$tmp/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/slurmctld.log
SlurmdLogFile=$tmp/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
MinJobAge=600
NodeName=$node NodeAddr=127.0.0.1 CPUs=2 State=UNKNOWN
PartitionName=test Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$tmp/slurm.conf"
slurmctld -D -i -f "$SLURM_CONF" >"$tmp/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -N "$node" -f "$SLURM_CONF" >"$tmp/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 60); do
  state=$(sinfo -h -n "$node" -o %t 2>/dev/null || true)
  [ "$state" = idle ] && break
  sleep 1
done
[ "$state" = idle ] || fail "the node did not come up (state '$state')"

# The unsharded sweep, here.
"$testbench" sweep "$src/tests/sweeps/tilt.yaml" --jobs 2 --out "$tmp/whole" >/dev/null 2>&1 || true
[ -f "$tmp/whole/summary.json" ] || fail "the unsharded sweep wrote no folder"

# The same on Slurm: 3 shards and the merge.
read -r array merge < <(SWEEP="$src/tests/sweeps/tilt.yaml" OUT="$tmp/out" SHARDS=3 CPUS=1 TESTBENCH="$testbench" \
  "$src/scripts/slurm/sweep.sbatch")
echo "slurm test: array job $array, merge job $merge"
for _ in $(seq 600); do
  merge_state=$(scontrol show job "$merge" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p')
  case "$merge_state" in COMPLETED | FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY) break ;; esac
  sleep 1
done
[ "$merge_state" = COMPLETED ] || fail "the merge job ended $merge_state"
for k in 1 2 3; do
  st=$(scontrol show job "${array}_$k" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -1)
  [ "$st" = COMPLETED ] || fail "array task $k ended '$st'"
done
diff -r "$tmp/whole" "$tmp/out" || fail "the merged folder differs from the unsharded sweep"
cmp "$tmp/whole/map.png" "$tmp/out/map.png" || fail "map.png differs"
echo "slurm test: PASS: 3 shards on Slurm merged to the unsharded sweep's bytes ($(find "$tmp/out" -type f | wc -l) files)"
