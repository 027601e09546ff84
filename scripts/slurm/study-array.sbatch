#!/usr/bin/env bash
# One shard of an `activeaero study linearization` per Slurm array task (docs/cluster.md).
#
#   sbatch --array=0-$((N-1)) study-array.sbatch N WORKDIR ACTIVEAERO [STUDY ARGS...]
#
# Array task K runs `ACTIVEAERO study linearization STUDY ARGS --shard K/N -o WORKDIR/shard-K`
# (K = SLURM_ARRAY_TASK_ID, 0-based). N is passed explicitly rather than read from the array size,
# so a resubmission of only some tasks (`--array=3`, with `--resume` among the study arguments)
# still runs shard 3 of N. Unless the study arguments set --jobs, the study uses as many threads as
# the task was given CPUs (sbatch --cpus-per-task, default 1). study-merge.sbatch combines the shards.
#SBATCH --job-name=aero-study
#SBATCH --ntasks=1
set -euo pipefail

if [ $# -lt 3 ]; then
  echo "usage: sbatch --array=0-\$((N-1)) $0 N WORKDIR ACTIVEAERO [STUDY ARGS...]" >&2
  exit 2
fi
shards=$1 workdir=$2 activeaero=$3
shift 3
k=${SLURM_ARRAY_TASK_ID:-}
if ! [[ $shards =~ ^[1-9][0-9]*$ ]]; then
  echo "study-array: shard count N must be a positive integer, got '$shards'" >&2
  exit 2
fi
if ! [[ $k =~ ^[0-9]+$ ]] || [ "$k" -ge "$shards" ]; then
  echo "study-array: SLURM_ARRAY_TASK_ID='$k' is not a shard of 0..$((shards - 1));" \
       "submit with sbatch --array=0-$((shards - 1))" >&2
  exit 2
fi

threads=(--jobs "${SLURM_CPUS_PER_TASK:-1}")
for a in "$@"; do
  case $a in --jobs | --jobs=*) threads=() ;; esac
done

cmd=("$activeaero" study linearization "$@" "${threads[@]}" --shard "$k/$shards" -o "$workdir/shard-$k")
echo "study-array: job ${SLURM_ARRAY_JOB_ID:-?}_$k on ${SLURMD_NODENAME:-?}: ${cmd[*]}"
exec "${cmd[@]}"
