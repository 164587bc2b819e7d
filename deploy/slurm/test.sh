#!/usr/bin/env bash
# Starts a one-node Slurm cluster on this machine (munge, slurmctld, slurmd, all state in a
# temporary folder), submits fig5 as a 4-task job array (each task with its own pong-server on
# the node) plus the afterok merge, waits for them, and checks that the merged summary.json
# and trials.csv are byte-identical to one unsharded run with the same seed, that the merge
# drew the plot, and that a requeued task resumes its shard. Needs root, slurm-wlm and munge
# (scripts/install-deps.sh).
#
#   deploy/slurm/test.sh [BUILD_DIR]      (default: ./build)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
build="$(cd "${1:-$root/build}" && pwd)"
agent="$build/agent/cli/bootstrap-agent"
server="$build/server/pong-server"
experiment_args=(--trials 4 --episodes 5 --seed 3)
shards=4
ctld_port=26817
slurmd_port=26818

work="$(mktemp -d /tmp/p2p-slurm.XXXXXX)"
chmod 755 "$work"
pids=()
cleanup() {
  if [ -n "${SLURM_CONF:-}" ] && [ -f "$work/jobs" ]; then
    read -r -a jobs <"$work/jobs"
    scancel "${jobs[@]}" 2>/dev/null || true
  fi
  for pid in "${pids[@]}"; do kill "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2>/dev/null || true; done
  rm -rf "$work"
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for log in "$work"/slurmctld.log "$work"/slurmd.log "$work"/out/logs/*; do
    [ -f "$log" ] && { echo "---- $log"; tail -n 20 "$log"; }
  done
  exit 1
}
# wait_for SECONDS COMMAND...: polls until COMMAND succeeds.
wait_for() {
  local deadline=$((SECONDS + $1))
  shift
  until "$@" >/dev/null 2>&1; do
    [ "$SECONDS" -lt "$deadline" ] || return 1
    sleep 0.5
  done
}

[ "$(id -u)" -eq 0 ] || { echo "deploy/slurm/test.sh starts Slurm's daemons: run it as root"; exit 1; }
for tool in munged slurmctld slurmd sbatch; do
  command -v "$tool" >/dev/null || { echo "no $tool: install slurm-wlm and munge (scripts/install-deps.sh)"; exit 1; }
done

# munge authenticates Slurm's messages; use a running munged, or start one.
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  install -d -o munge -g munge -m 0755 /run/munge
  if [ ! -f /etc/munge/munge.key ]; then setpriv --reuid=munge --regid=munge --init-groups mungekey --create; fi
  setpriv --reuid=munge --regid=munge --init-groups munged --foreground 2>"$work/munged.log" &
  pids+=($!)
  wait_for 20 sh -c 'munge -n | unmunge' || fail "munged did not start"
fi

host="$(hostname -s)"
mkdir -p "$work/state" "$work/spool"
cat >"$work/slurm.conf" <<CONF
ClusterName=p2p-test
SlurmctldHost=$host
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
MinJobAge=600
NodeName=$host CPUs=$(nproc) State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$work/slurm.conf"
slurmctld -D -i 2>"$work/slurmctld.stderr" &
pids+=($!)
slurmd -D 2>"$work/slurmd.stderr" &
pids+=($!)
wait_for 60 sh -c 'sinfo -h -o %T | grep -qx idle' || fail "the node did not come up idle"
echo "one-node cluster up: $(sinfo -h -o '%P %D node, %c CPUs, %T')"

start=$SECONDS
BOOTSTRAP_AGENT="$agent" PONG_SERVER="$server" P2P_SERVER=task \
  "$root/deploy/slurm/submit.sh" fig5 "$work/out" "$shards" "${experiment_args[@]}" ||
  fail "submit.sh failed"
cp "$work/out/logs/jobs" "$work/jobs"
read -r array_job merge_job <"$work/jobs"

# job_state JOB: the state slurmctld reports (kept MinJobAge seconds after the end).
job_state() { scontrol show job "$1" 2>/dev/null | sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' | head -n 1; }
merge_done() { case "$(job_state "$merge_job")" in COMPLETED | FAILED | CANCELLED | TIMEOUT) return 0 ;; *) return 1 ;; esac; }
wait_for 600 merge_done || fail "the merge job did not finish in 10 minutes ($(job_state "$merge_job"))"
for ((i = 0; i < shards; i++)); do
  state="$(job_state "${array_job}_$i")"
  [ "$state" = COMPLETED ] || fail "array task $i ended $state"
done
[ "$(job_state "$merge_job")" = COMPLETED ] || fail "the merge job ended $(job_state "$merge_job")"
echo "array $array_job ($shards tasks) and merge $merge_job completed in $((SECONDS - start)) s"

"$agent" experiment fig5 "${experiment_args[@]}" --out "$work/unsharded" --no-progress \
  --no-plots >/dev/null
cmp "$work/out/summary.json" "$work/unsharded/summary.json" ||
  fail "the merged summary.json differs from the unsharded run's"
cmp "$work/out/trials.csv" "$work/unsharded/trials.csv" ||
  fail "the merged trials.csv differs from the unsharded run's"
[ -s "$work/out/fig5.png" ] || fail "the merge drew no fig5.png"
for ((i = 0; i < shards; i++)); do
  grep -q "shard $i/$shards of fig5" "$work"/out/logs/shard-*_"$i".out || fail "no log of shard $i"
done
# A requeued task resumes its shard: drop one finished trial of shard 1, as if the task had
# been preempted before it, requeue the task, and expect that trial back, the same bytes.
unit="$work/out/shards/1/units/trial-000001-agent-02.csv"
[ -f "$unit" ] || fail "shard 1 has no $unit"
mv "$unit" "$work/dropped-unit.csv"
scontrol requeue "${array_job}_1" || fail "scontrol requeue ${array_job}_1 failed"
# Slurm holds a requeued job for two minutes before it is eligible; start it now.
scontrol update JobId="${array_job}_1" StartTime=now || fail "cannot release the requeued task"
requeued_done() { [ -f "$unit" ] && [ "$(job_state "${array_job}_1")" = COMPLETED ]; }
wait_for 180 requeued_done || fail "the requeued task did not finish ($(job_state "${array_job}_1"))"
cmp "$unit" "$work/dropped-unit.csv" || fail "the requeued task ran the dropped trial differently"
grep -q '(3 resumed, 1 run)' "$work"/out/logs/shard-*_1.out || fail "the requeued task did not resume"
echo "the requeued task 1 ran its missing trial again, the same bytes"
echo "the merged Slurm run equals the unsharded run (summary.json $(md5sum <"$work/out/summary.json" | cut -c1-32))"
echo "slurm: 1 passed, 0 failed"
