#!/bin/bash
# A real single-node Slurm cluster (slurmctld + slurmd on this host, configuration in a temp
# dir, recipe of shared/NOTES.md): submits a study as a job array plus its dependent merge job,
# then checks the merged lines and the summary byte for byte against the unsharded run.
#   test_slurm.sh CDNC_BINARY REPO_ROOT
# Exit 77 (ctest: skipped) with the reason only when Slurm cannot start here.
set -uo pipefail
CDNC=$(realpath "$1")
ROOT=$(realpath "$2")
SKIP=77

skip() { echo "SKIPPED: $*" >&2; exit $SKIP; }
fail() { echo "FAIL: $*" >&2; exit 1; }

for tool in slurmctld slurmd sbatch sinfo squeue munged munge unmunge; do
  command -v "$tool" >/dev/null || skip "$tool is not installed (scripts/install-deps.sh test installs slurm-wlm and munge)"
done
[ "$(id -u)" -eq 0 ] || skip "a private Slurm cluster needs root here (SlurmUser=root, munge key); run ctest as root"

D=$(mktemp -d /tmp/cdnc-slurm.XXXXXX)
started_munged=""
cleanup() {
  for daemon in slurmd slurmctld; do
    if [ -f "$D/$daemon.pid" ]; then
      pid=$(cat "$D/$daemon.pid")
      kill "$pid" 2>/dev/null
      for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
      kill -9 "$pid" 2>/dev/null
    fi
  done
  if [ -n "$started_munged" ] && [ -f "$D/munged.pid" ]; then kill "$(cat "$D/munged.pid")" 2>/dev/null; fi
  if [ "${KEEP:-0}" = 1 ]; then echo "kept $D" >&2; else rm -rf "$D"; fi
}
trap cleanup EXIT
trap 'exit 1' INT TERM

# ---- munge: reuse a running one, else start our own ------------------------------------------
if ! (munge -n | unmunge) >/dev/null 2>&1; then
  mkdir -p /etc/munge /var/lib/munge /var/log/munge /run/munge
  if [ ! -s /etc/munge/munge.key ]; then
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none || skip "cannot create the munge key"
  fi
  chown -R munge:munge /etc/munge /var/lib/munge /var/log/munge /run/munge 2>/dev/null || skip "no munge user"
  chmod 400 /etc/munge/munge.key
  munged --force --pid-file="$D/munged.pid" 2>"$D/munged.err" || skip "munged does not start: $(cat "$D/munged.err")"
  started_munged=1
  for _ in $(seq 50); do (munge -n | unmunge) >/dev/null 2>&1 && break; sleep 0.1; done
  (munge -n | unmunge) >/dev/null 2>&1 || skip "munge does not authenticate: $(cat "$D/munged.err")"
fi

# ---- slurm.conf in $D, on two free ports -----------------------------------------------------
read -r CTLD_PORT SLURMD_PORT < <(/usr/bin/python3 -c '
import socket
ports = []
socks = []
for _ in range(2):
    s = socket.socket(); s.bind(("127.0.0.1", 0)); ports.append(s.getsockname()[1]); socks.append(s)
print(*ports)')
HOST=$(hostname -s)
CPUS=$(nproc)
MEM=$(( $(free -m | awk '/^Mem:/ {print $7}') / 2 ))
mkdir -p "$D/state" "$D/spool" "$D/out"
cat > "$D/slurm.conf" <<CONF
ClusterName=cdnctest
SlurmctldHost=$HOST
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$D/state
SlurmdSpoolDir=$D/spool
SlurmctldPidFile=$D/slurmctld.pid
SlurmdPidFile=$D/slurmd.pid
SlurmctldLogFile=$D/slurmctld.log
SlurmdLogFile=$D/slurmd.log
SlurmctldPort=$CTLD_PORT
SlurmdPort=$SLURMD_PORT
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
MpiDefault=none
SchedulerType=sched/backfill
NodeName=$HOST CPUs=$CPUS RealMemory=$MEM State=UNKNOWN
PartitionName=main Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$D/slurm.conf
slurmctld -f "$SLURM_CONF" 2>"$D/slurmctld.err" || skip "slurmctld does not start: $(cat "$D/slurmctld.err" "$D/slurmctld.log" 2>/dev/null | tail -5)"
slurmd -f "$SLURM_CONF" 2>"$D/slurmd.err" || skip "slurmd does not start: $(cat "$D/slurmd.err" "$D/slurmd.log" 2>/dev/null | tail -5)"
idle=""
for _ in $(seq 60); do
  state=$(sinfo -h -N -o '%T' 2>/dev/null | head -1)
  if [ "$state" = idle ] || [ "$state" = mixed ]; then idle=1; break; fi
  sleep 0.5
done
[ -n "$idle" ] || skip "the Slurm node did not become idle (state '${state:-none}'): $(tail -5 "$D/slurmd.log" 2>/dev/null)"
echo "slurm up: $(sinfo -h -N -o '%N %T %c CPUs')"

# ---- the study, unsharded and as a job array -------------------------------------------------
cat > "$D/study.json" <<'JSON'
{"base": {"controller": {"kind": "kanayama"}, "trajectory": {"duration": 30}},
 "trials": 37, "seed": 11,
 "variations": [{"field": "robot.mass", "uniform": [7, 13]},
                {"field": "robot.inertia", "normal": [0.34, 0.1]},
                {"field": "initial_pose.theta", "uniform": [-0.5, 0.5]},
                {"field": "disturbance.amplitude", "choice": [0, 0.02, 0.05]}],
 "failure": {"rms_position": 0.1}}
JSON
"$CDNC" study --threads 1 "$D/study.json" > "$D/whole.jsonl" || fail "cdnc study failed"
"$CDNC" study-summary < "$D/whole.jsonl" > "$D/whole-summary.json" || fail "cdnc study-summary failed"
[ "$(wc -l < "$D/whole.jsonl")" -eq 37 ] || fail "the unsharded study printed $(wc -l < "$D/whole.jsonl") lines, not 37"

SHARDS=4
merge_job=$(CDNC="$CDNC" THREADS=1 timeout 300 "$ROOT/deploy/slurm/submit.sh" "$D/study.json" "$D/out" "$SHARDS" --wait) \
  || fail "the Slurm jobs failed: $(cat "$D"/out/*.log 2>/dev/null | tail -20)"
echo "merge job $merge_job done"
for ((i = 0; i < SHARDS; i++)); do
  [ -s "$D/out/shard-$i.jsonl" ] || fail "array task $i wrote no shard"
  lines=$(wc -l < "$D/out/shard-$i.jsonl")
  expected=$(( (37 - i + SHARDS - 1) / SHARDS ))
  [ "$lines" -eq "$expected" ] || fail "shard $i has $lines lines, expected $expected"
done
ls "$D"/out/cdnc-study-*_{0,1,2,3}.log >/dev/null 2>&1 || fail "the job array's task logs are missing: $(ls "$D/out")"
cmp "$D/whole.jsonl" "$D/out/trials.jsonl" || fail "the merged shards differ from the unsharded study"
cmp "$D/whole-summary.json" "$D/out/summary.json" || fail "the merge job's summary differs from the unsharded summary"
echo "PASS: $SHARDS array tasks + merge job = the unsharded study, byte for byte ($(wc -c < "$D/out/trials.jsonl") bytes)"

# ---- an optimiser comparison (`cdnc optimizers`), as a job array and its summary job ----------
cat > "$D/optimizers.json" <<'JSON'
{"controller": {"kind": "kanayama"}, "trajectory": {"duration": 8},
 "pso": {"particles": 8, "iterations": 3},
 "tuning": {"mode": "offline", "cmaes": {"population": 8}, "xnes": {"population": 8}, "sade": {"population": 8}}}
JSON
"$CDNC" optimizers --threads 1 --seeds 1-3 "$D/optimizers.json" > "$D/optimizers-whole.json" \
  || fail "cdnc optimizers failed"
summary_job=$(CDNC="$CDNC" THREADS=1 SEEDS=1-3 timeout 300 "$ROOT/deploy/slurm/submit-optimizers.sh" \
                "$D/optimizers.json" "$D/opt" 3 --wait) \
  || fail "the optimizer Slurm jobs failed: $(cat "$D"/opt/*.log 2>/dev/null | tail -20)"
[ "$(wc -l < "$D/opt/runs.jsonl")" -eq 12 ] || fail "the shards hold $(wc -l < "$D/opt/runs.jsonl") runs, not 12"
# Everything but the wall clock's evaluations per second is the unsharded run's.
/usr/bin/python3 - "$D/optimizers-whole.json" "$D/opt/summary.json" <<'PY' || fail "the Slurm summary differs from the unsharded one"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
for s in (a, b):
    for o in s["optimizers"]:
        o.pop("evaluations_per_second")
sys.exit(0 if a == b else 1)
PY
echo "PASS: 3 array tasks + summary job $summary_job = the unsharded optimizer comparison"
