#!/usr/bin/env bash
# make cluster-test: the recipes of docs/cluster.md run for real. Starts a private single-node
# Slurm (local-cluster.sh), submits a 3-shard `study linearization` and its dependent merge job
# with submit-study.sh (the script users submit with), waits for them, and compares the merged
# directory byte for byte with an unsharded run of the same study; then does the same with the
# GNU parallel recipe. Stops the daemons it started on every exit path. Exit 0 only if every
# file of both merged directories equals the unsharded run's.
set -euo pipefail

repo=$(cd "$(dirname "$0")/../.." && pwd)
bin=${AERO_BIN:-$repo/build/bin/activeaero}
work=$repo/build/cluster-test
export AERO_SLURM_DIR=${AERO_SLURM_DIR:-$repo/build/slurm-local}
cluster=$repo/scripts/slurm/local-cluster.sh
shards=3
study_args=(--sweep scenario.demand_step_N=1:50:6:log --set scenario.t_end_s=1)
wait_timeout_s=${CLUSTER_TEST_TIMEOUT_S:-300}
t_start=$SECONDS

say() { echo "cluster-test: $*"; }
fail() { echo "cluster-test: FAILED: $*" >&2; exit 1; }

# Every file of directory $1 equals the same file of $2, and neither has a file the other lacks.
same_tree() {
  local a=$1 b=$2 f n=0
  diff <(cd "$a" && find . -type f -printf '%P\n' | sort) <(cd "$b" && find . -type f -printf '%P\n' | sort) >&2 ||
    fail "$b and $a hold different files (diff above: < only in $a, > only in $b)"
  [ -f "$a/points.csv" ] || fail "$a has no points.csv"
  while IFS= read -r f; do
    cmp "$a/$f" "$b/$f" >&2 || fail "$b/$f differs from the unsharded run's $a/$f"
    n=$((n + 1))
  done < <(cd "$a" && find . -type f -printf '%P\n' | sort)
  say "$b == $a: $n files, byte for byte"
}

job_state() { scontrol -o show job "$1" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | head -n 1 | cut -d= -f2; }

# Waits until job $1 has ended; echoes its final state.
wait_for_job() {
  local id=$1 state="" deadline=$((SECONDS + wait_timeout_s))
  while [ "$SECONDS" -lt "$deadline" ]; do
    state=$(job_state "$id")
    case $state in
      COMPLETED | FAILED | CANCELLED | TIMEOUT | NODE_FAIL | OUT_OF_MEMORY | BOOT_FAIL | DEADLINE | PREEMPTED)
        echo "$state"; return 0 ;;
    esac
    sleep 0.5
  done
  echo "still ${state:-unknown} after ${wait_timeout_s} s"
}

show_logs() {
  local f
  for f in "$work"/slurm/logs/*; do
    [ -f "$f" ] && { echo "---- $f" >&2; tail -n 20 "$f" >&2; }
  done
  return 0
}

# (`study linearization --help` alone would not tell: CLI11 prints `study`'s help for an unknown
# subcommand and exits 0.)
study_help=$("$bin" study --help 2>&1 || true)
if ! grep -qE '^ +linearization ' <<<"$study_help" || ! grep -qE '^ +merge ' <<<"$study_help"; then
  fail "$bin has no 'study linearization' and 'study merge' (issue 9); build the release preset first"
fi
rm -rf "$work"
mkdir -p "$work"

trap 'bash "$cluster" stop' EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
bash "$cluster" start ||
  fail "could not start a local Slurm (slurm-wlm, munge: scripts/install-cluster-deps.sh; logs in $AERO_SLURM_DIR/log)"
# shellcheck disable=SC1091
source "$AERO_SLURM_DIR/env.sh"

eval "$(bash "$repo/scripts/slurm/submit-study.sh" -n "$shards" -o "$work/slurm" -b "$bin" \
  --sbatch=--time=10 -- "${study_args[@]}")"
[[ -n ${ARRAY_JOB_ID:-} && -n ${MERGE_JOB_ID:-} ]] || fail "submit-study.sh printed no job ids"

say "unsharded reference run"
timeout "$wait_timeout_s" "$bin" study linearization "${study_args[@]}" -o "$work/unsharded" \
  >"$work/unsharded.log" 2>&1 || { tail -n 20 "$work/unsharded.log" >&2; fail "the unsharded run failed"; }

say "waiting for array job $ARRAY_JOB_ID and merge job $MERGE_JOB_ID"
merge_state=$(wait_for_job "$MERGE_JOB_ID")
scontrol -o show job "$ARRAY_JOB_ID" 2>/dev/null |
  grep -oE 'ArrayTaskId=[0-9]+|JobState=[A-Z_]+|ExitCode=[0-9:]+' | paste -d ' ' - - - |
  sed 's/^/cluster-test:   shard task /'
say "  merge job: $merge_state"
if [ "$merge_state" != COMPLETED ]; then
  show_logs
  squeue >&2 || true
  fail "the merge job ended $merge_state, not COMPLETED (logs above, all in $work/slurm/logs)"
fi
same_tree "$work/unsharded" "$work/slurm/merged"

say "GNU parallel recipe: $shards shards on this box, then merge"
mkdir -p "$work/parallel"
timeout "$wait_timeout_s" parallel --will-cite --quote --halt now,fail=1 \
  "$bin" study linearization "${study_args[@]}" --jobs 1 --shard "{}/$shards" -o "$work/parallel/shard-{}" \
  ::: $(seq 0 $((shards - 1))) >"$work/parallel/shards.log" 2>&1 ||
  { tail -n 20 "$work/parallel/shards.log" >&2; fail "a GNU parallel shard failed"; }
parallel_shards=()
for ((k = 0; k < shards; k++)); do parallel_shards+=("$work/parallel/shard-$k"); done
timeout "$wait_timeout_s" "$bin" study merge "${parallel_shards[@]}" -o "$work/parallel/merged" >"$work/parallel/merge.log" 2>&1 ||
  { tail -n 20 "$work/parallel/merge.log" >&2; fail "merging the GNU parallel shards failed"; }
same_tree "$work/unsharded" "$work/parallel/merged"

say "passed in $((SECONDS - t_start)) s"
