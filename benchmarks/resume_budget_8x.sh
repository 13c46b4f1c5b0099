#!/usr/bin/env bash
# Resume the eight-times-budget study (suites/budget-8x.yaml) where the last session left it,
# with the code it started with: a worktree at its fixed commit, holding the store as main has
# it (finished trials, their policies and the mid-trial checkpoints, whose key is that
# commit's source hash), its own .venv from the lock, then this checkout's
# benchmarks/run_study.sh in the background on it (STUDY_ROOT), Half Cheetah first: the trials
# run the fixed commit's code, and the store is committed by today's rule, which keeps only
# the newest checkpoints in the history. The store's commits go to the branch `study`; land the
# store on main by copying (`benchmarks/land_store.sh ../study results/reference/budget-8x`),
# not by merging the branch (the script says why).
#   benchmarks/resume_budget_8x.sh [WORKTREE]      (default ../study)
# DRY=1 prepares the worktree and its store and stops before installing and running.
# Stop it with SIGTERM: pkill -TERM -f "robench run suites/budget-8x.yaml"
set -euo pipefail
cd "$(dirname "$0")/.."
MAIN=$PWD
FIXED=9eae622  # the commit that declared the study; every trial of it runs this code
TREE=${1:-../study}
STORE=results/reference/budget-8x
. benchmarks/worktree.sh
worktree "$TREE" study "$FIXED"
cd "$TREE"
changed=$(git diff --name-only "$FIXED" HEAD -- . ":(exclude)$STORE" | head -1)
if [ -n "$changed" ]; then
  echo "the worktree's code differs from $FIXED ($changed …): its trials would not be the study's" >&2
  exit 2
fi
# the store as main has it, when main is ahead (a session merged it and this branch is new)
if [ -d "$MAIN/$STORE" ]; then
  mine=$( (find "$STORE" -name DONE 2>/dev/null || true) | wc -l)
  theirs=$(find "$MAIN/$STORE" -name DONE | wc -l)
  if [ "$theirs" -gt "$mine" ]; then
    rm -rf "$STORE" && mkdir -p "$(dirname "$STORE")" && cp -a "$MAIN/$STORE" "$STORE"
    git add -A -- "$STORE" && git commit -q -m "budget-8x: the store as main has it ($theirs trials done)" -- "$STORE"
  fi
fi
if [ -n "${DRY:-}" ]; then
  echo "ready in $PWD: $( (find "$STORE" -name DONE 2>/dev/null || true) | wc -l) trials done"
  exit 0
fi
test -x .venv/bin/robench || make install
STUDY_ROOT=$PWD nohup setsid "$MAIN/benchmarks/run_study.sh" suites/budget-8x.yaml budget-8x task=half-cheetah \
  > /tmp/budget-8x.log 2>&1 < /dev/null &
echo "budget-8x resumed in $PWD (log: /tmp/budget-8x.log)"
