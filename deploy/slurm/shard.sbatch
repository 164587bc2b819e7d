#!/usr/bin/env bash
# One shard of a bootstrap-agent experiment, as a task of a Slurm job array.
#
#   sbatch --array=0-(N-1) deploy/slurm/shard.sbatch EXPERIMENT OUT [experiment options...]
#
# Task i of N runs `bootstrap-agent experiment EXPERIMENT --shard i/N` into OUT/shards/i, with
# as many jobs as the task has CPUs. OUT must be on a filesystem every node sees. The server:
#   P2P_SERVER unset or "embedded"  the agent's embedded server (inproc, no network)
#   P2P_SERVER=task                 a pong-server started by the task on its node, on loopback
#   P2P_SERVER=tcp://HOST:PORT      a shared pong-server (or pass --server yourself)
# BOOTSTRAP_AGENT and PONG_SERVER name the binaries (default: found on PATH).
# A requeued task (preemption, node failure) reruns the same command into the same folder,
# and the experiment skips the trials it finished: the shard resumes.
#SBATCH --job-name=p2p-shard
#SBATCH --requeue
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%A_%a.out
set -euo pipefail
if [ "$#" -lt 2 ]; then
  echo "usage: sbatch --array=0-(N-1) $0 EXPERIMENT OUT [experiment options...]" >&2
  exit 2
fi
experiment="$1"
out="$2"
shift 2
if [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "not a job array task: submit with sbatch --array=0-(N-1)" >&2
  exit 2
fi
# --shard i/N needs the tasks numbered 0..N-1.
if [ "$SLURM_ARRAY_TASK_MIN" -ne 0 ] || [ "$SLURM_ARRAY_TASK_MAX" -ne $((SLURM_ARRAY_TASK_COUNT - 1)) ]; then
  echo "the array must be 0-(N-1) with step 1, not $SLURM_ARRAY_TASK_MIN-$SLURM_ARRAY_TASK_MAX" \
    "with $SLURM_ARRAY_TASK_COUNT tasks" >&2
  exit 2
fi
agent="${BOOTSTRAP_AGENT:-bootstrap-agent}"
shard_dir="$out/shards/$SLURM_ARRAY_TASK_ID"
mkdir -p "$shard_dir"

server_args=()
case "${P2P_SERVER:-embedded}" in
  embedded) ;;
  task)
    # A free loopback port per task, so tasks sharing a node do not collide.
    ready="$(mktemp "${TMPDIR:-/tmp}/pong-server-ready.XXXXXX")"
    rm -f "$ready"
    "${PONG_SERVER:-pong-server}" --bind 'tcp://127.0.0.1:*' --stream '' --ready-file "$ready" \
      --name "slurm-$SLURM_JOB_ID" --log-level warn &
    server_pid=$!
    trap 'kill "$server_pid" 2>/dev/null || true; rm -f "$ready"' EXIT
    for _ in $(seq 100); do
      [ -s "$ready" ] && break
      kill -0 "$server_pid" 2>/dev/null || { echo "pong-server did not start" >&2; exit 1; }
      sleep 0.1
    done
    endpoint="$(sed -n 's/.*"endpoint":"\([^"]*\)".*/\1/p' "$ready")"
    [ -n "$endpoint" ] || { echo "pong-server wrote no endpoint to $ready" >&2; exit 1; }
    server_args=(--server "$endpoint")
    ;;
  *) server_args=(--server "$P2P_SERVER") ;;
esac

echo "shard $SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT of $experiment on $(hostname) into $shard_dir"
"$agent" experiment "$experiment" --shard "$SLURM_ARRAY_TASK_ID/$SLURM_ARRAY_TASK_COUNT" \
  --out "$shard_dir" --jobs "${SLURM_CPUS_PER_TASK:-1}" --no-progress --no-plots \
  "${server_args[@]}" "$@"
