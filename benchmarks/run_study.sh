#!/usr/bin/env bash
# Run a suite into results/reference/ in the background and commit its store every few minutes
# (finished trials and mid-trial checkpoints), so that an interrupted run loses at most a few
# minutes and a rerun (here or from a clone) resumes from what is committed.
#   benchmarks/run_study.sh SUITE_FILE SUITE_NAME [FIRST_FILTER]
# FIRST_FILTER (an --only filter, e.g. task=hopper,task=half-cheetah) runs those trials first.
# Environment: ROBENCH, WORKERS (2), EVERY (seconds between commits, 300), ONLY (an --only
# filter: run those trials and stop), REPLACE (1: --replace, when the suite file gained trials
# since its store was written; a trial no longer planned stays on disk).
# To stop it: kill the driver, `pkill -TERM -f "robench run $SUITE_FILE"` (a background job
# ignores SIGINT); it stops its workers, this script commits what is done and exits.
set -u
cd "$(dirname "$0")/.."
SUITE_FILE=$1
SUITE=$2
FIRST=${3:-}
ROBENCH=${ROBENCH:-.venv/bin/robench}
STORE=results/reference
commit() {
  git add -- "$STORE/$SUITE" 2>/dev/null || return 0
  n=$(find "$STORE/$SUITE" -name DONE | wc -l)
  git commit -q -m "$SUITE reproduction: $n trials done (committed as the run goes)" -- "$STORE/$SUITE" \
    >/dev/null 2>&1 && echo "$(date -u +%H:%M:%S) committed $n trials"
}
run() {
  "$ROBENCH" run "$SUITE_FILE" --results "$STORE" --workers "${WORKERS:-2}" \
    ${REPLACE:+--replace} "$@"
}
start=$(date +%s)
if [ -n "${ONLY:-}" ]; then run --only "$ONLY" &
elif [ -n "$FIRST" ]; then (run --only "$FIRST" && run) &
else run & fi
job=$!
while kill -0 "$job" 2>/dev/null; do
  sleep "${EVERY:-300}"
  commit
done
wait "$job"; rc=$?
commit
echo "$SUITE suite finished with exit code $rc after $(( $(date +%s) - start )) s"
exit "$rc"  # a stopped run stops whatever script called this one
