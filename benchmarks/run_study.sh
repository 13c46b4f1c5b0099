#!/usr/bin/env bash
# Run a suite into results/reference/ in the background and commit its store every few minutes
# (finished trials and mid-trial checkpoints), so that an interrupted run loses at most a few
# minutes and a rerun (here or from a clone) resumes from what is committed.
#   benchmarks/run_study.sh SUITE_FILE SUITE_NAME [FIRST_FILTER]
# FIRST_FILTER (an --only filter, e.g. task=hopper,task=half-cheetah) runs those trials first.
# Environment: STUDY_ROOT (the checkout to run in, default this script's: a worktree at a
# study's fixed commit runs its trials with its own code and this commit rule), ROBENCH,
# WORKERS (2), EVERY (seconds between commits, 300), ONLY (an --only
# filter: run those trials and stop), REPLACE (1: --replace, when the suite file gained trials
# since its store was written; a trial no longer planned stays on disk).
# To stop it: kill the driver, `pkill -TERM -f "robench run $SUITE_FILE"` (a background job
# ignores SIGINT); it stops its workers, this script commits what is done and exits.
# Finished trials go into commits of their own, kept. The mid-trial checkpoints go into one
# commit on top, which the next round replaces while no other branch holds it: a checkpoint
# is rewritten every few minutes and is deleted once its trial finishes, so stacking each
# version would make a day's study carry hundreds of MB of history that no one reads (and a
# submission has a size limit); the history keeps each finished trial once and only the
# newest checkpoints.
set -u
cd "${STUDY_ROOT:-$(dirname "$0")/..}"
SUITE_FILE=$1
SUITE=$2
FIRST=${3:-}
ROBENCH=${ROBENCH:-.venv/bin/robench}
STORE=results/reference
CKPT="$STORE/$SUITE/.checkpoints"
ROLLING="$SUITE: the mid-trial checkpoints"  # the subject of the commit the next one replaces
replaceable() {  # HEAD is such a commit, and no branch but this one holds it
  [ "$(git log -1 --format=%s 2>/dev/null)" = "$ROLLING" ] || return 1
  [ "$(git for-each-ref --contains HEAD --format=x refs/heads | wc -l)" -le 1 ]
}
commit() {
  [ -d "$STORE/$SUITE" ] || return 0
  if replaceable; then git reset -q HEAD~1; fi  # the files stay; its commit goes
  n=$(find "$STORE/$SUITE" -name DONE | wc -l)
  git add -A -- "$STORE/$SUITE" ":(exclude)$CKPT" 2>/dev/null
  git commit -q -m "$SUITE reproduction: $n trials done (committed as the run goes)" \
    -- "$STORE/$SUITE" ":(exclude)$CKPT" >/dev/null 2>&1 && echo "$(date -u +%H:%M:%S) committed $n trials"
  git add -A -- "$CKPT" 2>/dev/null
  git commit -q -m "$ROLLING" -- "$CKPT" >/dev/null 2>&1 || true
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
