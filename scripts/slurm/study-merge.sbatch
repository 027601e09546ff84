#!/usr/bin/env bash
# Merges the N shards written by study-array.sbatch into the output of one unsharded run
# (docs/cluster.md). Submit it to run after every array task succeeded:
#
#   sbatch --dependency=afterok:ARRAY_JOB_ID --kill-on-invalid-dep=yes \
#          study-merge.sbatch N WORKDIR ACTIVEAERO
#
# Runs `ACTIVEAERO study merge WORKDIR/shard-0 ... WORKDIR/shard-(N-1) -o WORKDIR/merged`.
#SBATCH --job-name=aero-study-merge
#SBATCH --ntasks=1
set -euo pipefail

if [ $# -ne 3 ]; then
  echo "usage: sbatch [--dependency=afterok:ARRAY_JOB_ID] $0 N WORKDIR ACTIVEAERO" >&2
  exit 2
fi
shards=$1 workdir=$2 activeaero=$3
if ! [[ $shards =~ ^[1-9][0-9]*$ ]]; then
  echo "study-merge: shard count N must be a positive integer, got '$shards'" >&2
  exit 2
fi

dirs=()
for ((k = 0; k < shards; k++)); do dirs+=("$workdir/shard-$k"); done
cmd=("$activeaero" study merge "${dirs[@]}" -o "$workdir/merged")
echo "study-merge: job ${SLURM_JOB_ID:-?} on ${SLURMD_NODENAME:-?}: ${cmd[*]}"
exec "${cmd[@]}"
