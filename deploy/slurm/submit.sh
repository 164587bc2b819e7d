#!/usr/bin/env bash
# Submits a bootstrap-agent experiment to Slurm: N shard tasks as one job array and a merge
# job that starts when every task succeeded (afterok). Prints the two job ids.
#
#   deploy/slurm/submit.sh EXPERIMENT OUT N [experiment options...]
#   e.g. deploy/slurm/submit.sh fig5 /shared/results/fig5 16 --trials 200
#
# OUT must be on a filesystem every node sees. Options for sbatch (partition, account, time,
# CPUs per task) go in SBATCH_ARGS, e.g. SBATCH_ARGS="--partition=long --cpus-per-task=4".
# P2P_SERVER, BOOTSTRAP_AGENT and PONG_SERVER are passed to the tasks (see shard.sbatch).
set -euo pipefail
if [ "$#" -lt 3 ]; then
  echo "usage: $0 EXPERIMENT OUT N [experiment options...]" >&2
  exit 2
fi
here="$(cd "$(dirname "$0")" && pwd)"
experiment="$1"
out="$2"
shards="$3"
shift 3
mkdir -p "$out/logs"
read -r -a sbatch_args <<<"${SBATCH_ARGS:-}"
array_job="$(sbatch --parsable --export=ALL --array="0-$((shards - 1))" \
  --output="$out/logs/shard-%A_%a.out" "${sbatch_args[@]}" \
  "$here/shard.sbatch" "$experiment" "$out" "$@")"
array_job="${array_job%%;*}"
merge_job="$(sbatch --parsable --export=ALL --dependency="afterok:$array_job" \
  --output="$out/logs/merge-%j.out" "${sbatch_args[@]}" \
  "$here/merge.sbatch" "$out" "$shards")"
merge_job="${merge_job%%;*}"
echo "shards: job array $array_job (0-$((shards - 1))); merge: job $merge_job (afterok)"
echo "$array_job $merge_job" >"$out/logs/jobs"
