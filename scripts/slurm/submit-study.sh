#!/usr/bin/env bash
# Submits a sharded `activeaero study linearization` to Slurm (docs/cluster.md): an array job of
# study-array.sbatch, one task per shard, and study-merge.sbatch, which runs only after every task
# succeeded (afterok) and is cancelled if one fails (--kill-on-invalid-dep=yes).
#
#   scripts/slurm/submit-study.sh -n N -o WORKDIR [-b ACTIVEAERO] [--tasks LIST] [--sbatch OPT]...
#                                 [--] STUDY ARGS...
#
#   -n, --shards N      number of shards (array tasks 0..N-1)
#   -o, --workdir DIR   task K writes DIR/shard-K, the merge DIR/merged, Slurm's logs go to DIR/logs
#   -b, --bin PATH      the activeaero executable (default $AERO_BIN, else build/bin/activeaero)
#   --tasks LIST        array indices to run (default 0-(N-1)); e.g. `--tasks 3 -- ... --resume`
#                       reruns shard 3 only, then merges all N again
#   --sbatch OPT        an extra sbatch option for both jobs (repeatable): --sbatch=--time=30
#   STUDY ARGS          passed to every shard: -c FILE, --set K=V, --sweep KEY=SPEC, --resume, ...
#
# Prints ARRAY_JOB_ID=<id> and MERGE_JOB_ID=<id> on stdout (eval-able); progress on stderr.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)

usage() { sed -n '2,17s/^# \{0,1\}//p' "$0" >&2; exit 2; }
die() { echo "submit-study: $*" >&2; exit 2; }

shards="" workdir="" bin=${AERO_BIN:-} tasks="" sbatch_opts=()
while [ $# -gt 0 ]; do
  case $1 in
    -n | --shards) [ $# -ge 2 ] || usage; shards=$2; shift 2 ;;
    --shards=*) shards=${1#*=}; shift ;;
    -o | --workdir) [ $# -ge 2 ] || usage; workdir=$2; shift 2 ;;
    --workdir=*) workdir=${1#*=}; shift ;;
    -b | --bin) [ $# -ge 2 ] || usage; bin=$2; shift 2 ;;
    --bin=*) bin=${1#*=}; shift ;;
    --tasks) [ $# -ge 2 ] || usage; tasks=$2; shift 2 ;;
    --tasks=*) tasks=${1#*=}; shift ;;
    --sbatch) [ $# -ge 2 ] || usage; sbatch_opts+=("$2"); shift 2 ;;
    --sbatch=*) sbatch_opts+=("${1#*=}"); shift ;;
    -h | --help) usage ;;
    --) shift; break ;;
    *) break ;;
  esac
done
study_args=("$@")

[[ $shards =~ ^[1-9][0-9]*$ ]] || die "-n/--shards must be a positive integer, got '${shards}'"
[ -n "$workdir" ] || die "-o/--workdir DIR is required"
for a in "${study_args[@]}"; do
  case $a in
    --shard | --shard=* | -o | --output | --output=*)
      die "'$a' is set per task by the script; leave it out of the study arguments" ;;
  esac
done
if [ -z "$bin" ]; then
  bin=$repo/build/bin/activeaero
  [ -x "$bin" ] || bin=$(command -v activeaero || true)
fi
[[ -n $bin && -x $bin ]] || die "no activeaero executable (build it, or pass -b PATH / set AERO_BIN)"
command -v sbatch >/dev/null || die "sbatch not found (is this a Slurm submit host?)"

bin=$(cd "$(dirname "$bin")" && pwd)/$(basename "$bin")
mkdir -p "$workdir/logs"
workdir=$(cd "$workdir" && pwd)
tasks=${tasks:-0-$((shards - 1))}

array_id=$(sbatch --parsable "${sbatch_opts[@]}" --array="$tasks" \
  --output="$workdir/logs/shard-%A_%a.out" \
  "$here/study-array.sbatch" "$shards" "$workdir" "$bin" "${study_args[@]}")
array_id=${array_id%%;*}
merge_id=$(sbatch --parsable "${sbatch_opts[@]}" --dependency="afterok:$array_id" --kill-on-invalid-dep=yes \
  --output="$workdir/logs/merge-%j.out" \
  "$here/study-merge.sbatch" "$shards" "$workdir" "$bin")
merge_id=${merge_id%%;*}

echo "submit-study: array job $array_id (tasks $tasks of $shards shards -> $workdir/shard-K)," \
     "merge job $merge_id after it (-> $workdir/merged); logs in $workdir/logs" >&2
echo "ARRAY_JOB_ID=$array_id"
echo "MERGE_JOB_ID=$merge_id"
