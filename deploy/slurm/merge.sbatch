#!/usr/bin/env bash
# Merges the shards of deploy/slurm/shard.sbatch into OUT: trials.csv, summary.json and the
# plots, the same as one unsharded run. Submitted by submit.sh with afterok on the array.
#
#   sbatch --dependency=afterok:ARRAY_JOB deploy/slurm/merge.sbatch OUT N [merge options...]
#SBATCH --job-name=p2p-merge
#SBATCH --requeue
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-%j.out
set -euo pipefail
if [ "$#" -lt 2 ]; then
  echo "usage: sbatch --dependency=afterok:ARRAY_JOB $0 OUT N [merge options...]" >&2
  exit 2
fi
out="$1"
shards="$2"
shift 2
dirs=()
for ((i = 0; i < shards; i++)); do dirs+=("$out/shards/$i"); done
"${BOOTSTRAP_AGENT:-bootstrap-agent}" merge "${dirs[@]}" --out "$out" "$@"
