#!/usr/bin/env bash
# Resume the tuned arm (benchmarks/tuned_arm.py) where the last session left it, with the code
# its tuning started with: a worktree at its fixed commit, holding the arm's store as main has
# it (results/reference/tuned-hopper: the Optuna studies in optuna.db, then the tuned suite's
# trials), its own .venv from the lock, then in the background: the tuning's remaining trials
# (each method's study continues), the tuned suite written from the studies' best values, and
# benchmarks/run_study.sh on it. The store's commits go to the branch `tuned`; land the store
# on main by copying (`benchmarks/land_store.sh ../tuned results/reference/tuned-hopper`, and
# its suites/tuned-hopper.yaml), not by merging the branch (the
# script says why).
#   benchmarks/resume_tuned_arm.sh [WORKTREE]      (default ../tuned)
# DRY=1 prepares the worktree and its store and stops before installing and running.
# Stop it with SIGTERM: pkill -TERM -f "tuned_arm.py tune"; pkill -TERM -f "robench run suites/tuned-hopper.yaml"
set -euo pipefail
cd "$(dirname "$0")/.."
MAIN=$PWD
FIXED=6c503cc  # the commit the tuning started from; every trial of the arm runs this code
TREE=${1:-../tuned}
STORE=results/reference/tuned-hopper
. benchmarks/worktree.sh
worktree "$TREE" tuned "$FIXED"
cd "$TREE"
changed=$(git diff --name-only "$FIXED" HEAD -- . ":(exclude)$STORE" ":(exclude)suites/tuned-hopper.yaml" | head -1)
if [ -n "$changed" ]; then
  echo "the worktree's code differs from $FIXED ($changed …): its trials would not be the arm's" >&2
  exit 2
fi
# the store as main has it, when main's holds more (a session merged it and this branch is
# new): more finished trials, or as many and more finished tuning trials. Never by file
# times: a checkout lays every file anew, and a newer-looking older store once replaced two
# finished trials.
held() {  # "DONE-count tuning-trials" of the store $1
  local done tuning=0
  done=$( (find "$1" -name DONE 2>/dev/null || true) | wc -l)
  if [ -f "$1/optuna.db" ]; then
    tuning=$(python3 -c "import sqlite3,sys; print(sqlite3.connect(sys.argv[1]).execute(\"select count(*) from trials where state='COMPLETE'\").fetchone()[0])" "$1/optuna.db")
  fi
  echo "$done $tuning"
}
if [ -d "$MAIN/$STORE" ] && read -r mine_done mine_tuning < <(held "$STORE") \
    && read -r main_done main_tuning < <(held "$MAIN/$STORE") \
    && { [ "$main_done" -gt "$mine_done" ] \
         || { [ "$main_done" -eq "$mine_done" ] && [ "$main_tuning" -gt "$mine_tuning" ]; }; }; then
  rm -rf "$STORE" && mkdir -p "$(dirname "$STORE")" && cp -a "$MAIN/$STORE" "$STORE"
  git add -A -- "$STORE" && git commit -q -m "tuned-hopper: the store as main has it" -- "$STORE" || true
fi
if [ -n "${DRY:-}" ]; then
  echo "ready in $PWD"
  exit 0
fi
test -x .venv/bin/robench || make install
nohup setsid bash -c '
  commit() { git add -A -- '"$STORE"' suites/tuned-hopper.yaml 2>/dev/null; git commit -q -m "tuned-hopper: $1" -- '"$STORE"' suites/tuned-hopper.yaml 2>/dev/null && echo "$(date -u +%T) committed"; }
  .venv/bin/python benchmarks/tuned_arm.py tune & job=$!
  while kill -0 $job 2>/dev/null; do sleep 300; commit "tuning studies as they run"; done
  wait $job || exit $?
  commit "tuning complete"
  test -f suites/tuned-hopper.yaml || .venv/bin/python benchmarks/tuned_arm.py suite
  commit "the tuned suite, from the studies best values"
  WORKERS=${WORKERS:-1} benchmarks/run_study.sh suites/tuned-hopper.yaml tuned-hopper
' > /tmp/tuned-arm.log 2>&1 < /dev/null &
echo "tuned arm resumed in $PWD (log: /tmp/tuned-arm.log)"
