#!/usr/bin/env bash
# Run suites/reduced.yaml into results/reference/ in the background and commit the store every
# few minutes (finished trials and mid-trial checkpoints), so that an interrupted run loses at
# most a few minutes and a rerun (here or from a clone) resumes from what is committed.
# Hopper and Half Cheetah go first, Reacher (the longest) last.
#   nohup benchmarks/run_reduced.sh > results/reduced-run.log 2>&1 &
set -u
cd "$(dirname "$0")/.."
ROBENCH=${ROBENCH:-.venv/bin/robench}
STORE=results/reference
SUITE=reduced
commit() {
  git add -- "$STORE/$SUITE" 2>/dev/null || return 0
  n=$(find "$STORE/$SUITE" -name DONE | wc -l)
  git commit -q -m "$SUITE reproduction: $n trials done (committed as the run goes)" -- "$STORE/$SUITE" \
    2>/dev/null && echo "$(date -u +%H:%M:%S) committed $n trials"
}
start=$(date +%s)
(
  "$ROBENCH" run suites/reduced.yaml --results "$STORE" --workers "${WORKERS:-2}" \
    --only task=hopper --only task=half-cheetah &&
    "$ROBENCH" run suites/reduced.yaml --results "$STORE" --workers "${WORKERS:-2}"
) &
run=$!
while kill -0 "$run" 2>/dev/null; do
  sleep "${EVERY:-300}"
  commit
done
wait "$run"; rc=$?
commit
echo "$SUITE suite finished with exit code $rc after $(( $(date +%s) - start )) s"
