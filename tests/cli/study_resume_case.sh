#!/usr/bin/env bash
# study linearization survives being killed: an uninterrupted reference run; a run killed with
# SIGKILL once a few points are journaled, then --resume; a run stopped by SIGINT (exit 130, the
# message says where it stopped and how to resume), then --resume; both must give byte-for-byte the
# reference's files. A --resume with a different sweep is refused (exit 2) and leaves the journal.
#   study_resume_case.sh WORKDIR EXE
set -u
work=$1 exe=$2
rm -rf "$work"
mkdir -p "$work"
# 10 s per point: long enough (≈ 20 ms a point with the optimised CVODE) that a kill lands mid-study.
args=(study linearization --set scenario.t_end_s=10 --sweep scenario.demand_step_N=0.5:30:24 --jobs 1)
fail() { echo "FAIL: $*"; exit 1; }

"$exe" "${args[@]}" -o "$work/reference" >/dev/null 2>&1 || fail "reference run failed"

# Waits until DIR/journal.jsonl holds at least N points (header + N lines), at most 120 s.
wait_for_points() {
  local journal=$1/journal.jsonl n=$2 pid=$3
  for _ in $(seq 1 12000); do
    if [ -f "$journal" ] && [ "$(wc -l <"$journal")" -gt "$n" ]; then return 0; fi
    kill -0 "$pid" 2>/dev/null || return 1
    sleep 0.01
  done
  return 1
}

compare() {
  local dir=$1
  for f in "$work"/reference/*; do
    cmp -s "$f" "$dir/$(basename "$f")" || fail "$dir/$(basename "$f") differs from the uninterrupted run's"
  done
  [ ! -e "$dir/journal.jsonl" ] || fail "$dir/journal.jsonl left behind after the study finished"
  [ "$(ls -A "$dir" | wc -l)" -eq "$(ls -A "$work/reference" | wc -l)" ] || fail "$dir holds other files: $(ls -A "$dir")"
}

# SIGKILL mid-study.
"$exe" "${args[@]}" -o "$work/killed" >/dev/null 2>&1 &
pid=$!
wait_for_points "$work/killed" 3 "$pid" || fail "the run ended before 3 points were journaled"
kill -KILL "$pid"
wait "$pid" 2>/dev/null
done_points=$(($(wc -l <"$work/killed/journal.jsonl") - 1))
[ "$done_points" -lt 24 ] || fail "the run finished all 24 points before it was killed"
echo "killed after $done_points journaled points"

# A different sweep is refused and the journal kept.
"$exe" study linearization --set scenario.t_end_s=10 --sweep scenario.demand_step_N=0.5:30:25 --jobs 1 \
  -o "$work/killed" --resume >"$work/out" 2>&1
rc=$?
[ "$rc" -eq 2 ] || fail "a resume with a different sweep exited $rc, expected 2: $(cat "$work/out")"
grep -q "journal of a different study: the sweep differs" "$work/out" || fail "no 'different study' message: $(cat "$work/out")"
[ -f "$work/killed/journal.jsonl" ] || fail "the refused resume removed the journal"
# Without --resume, the unfinished study is not overwritten.
"$exe" "${args[@]}" -o "$work/killed" >"$work/out" 2>&1
[ $? -eq 2 ] && grep -q "holds an unfinished study; add --resume" "$work/out" || fail "rerun without --resume: $(cat "$work/out")"

"$exe" "${args[@]}" -o "$work/killed" --resume >"$work/out" 2>&1 || fail "resume failed: $(cat "$work/out")"
grep -q "Resuming: $done_points of 24 points already done" "$work/out" || fail "no 'Resuming' line: $(cat "$work/out")"
compare "$work/killed"

# SIGINT mid-study: a clean stop that says where and how to resume.
"$exe" "${args[@]}" -o "$work/interrupted" >/dev/null 2>"$work/err" &
pid=$!
wait_for_points "$work/interrupted" 2 "$pid" || fail "the run ended before 2 points were journaled"
kill -INT "$pid"
wait "$pid"
rc=$?
[ "$rc" -eq 130 ] || fail "SIGINT: exit status $rc, expected 130"
grep -Eq "^activeaero: SIGINT received, stopped after [0-9]+ of 24 points; the finished points are kept in .*journal.jsonl" "$work/err" ||
  fail "SIGINT message: $(cat "$work/err")"
grep -q -- "--resume$" "$work/err" || fail "the SIGINT message does not show the resume command: $(cat "$work/err")"
"$exe" "${args[@]}" -o "$work/interrupted" --resume >/dev/null 2>&1 || fail "resume after SIGINT failed"
compare "$work/interrupted"
echo "ok: killed and interrupted studies resumed to the reference output"
rm -rf "$work"
