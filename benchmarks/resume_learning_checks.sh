#!/usr/bin/env bash
# Run (or resume) the paper suite's two learning decisions in the background, with the code
# they were declared with: a worktree at its fixed commit, its own .venv from the lock, then:
#   1. the learning check of Ant v1 (no contact forces), both sides, seeds 2, 4, 6 at 10^6
#      (benchmarks/learning.py; resumable, its JSON committed every few minutes);
#   2. Humanoid's advantage rule: suites/humanoid-advantage-{batch,minibatch}.yaml, the two
#      arms side by side on one worker each, seeds in order, so that both meet the same
#      machine load (benchmarks/run_study.sh commits each store as it grows, mid-trial
#      checkpoints too; a trial's numbers do not depend on the load, only its seconds);
#   3. the decision file and figure (benchmarks/humanoid_advantage.py) and the Ant report.
# Their commits go to the branch `learning`; merge it into main to land them.
#   benchmarks/resume_learning_checks.sh [WORKTREE]      (default ../learning)
# DRY=1 prepares the worktree and stops before installing and running.
# Stop it with SIGTERM: pkill -TERM -f "learning.py --robots ant"; pkill -TERM -f "robench run suites/humanoid-advantage"
set -euo pipefail
cd "$(dirname "$0")/.."
FIXED=${FIXED:-HEAD}  # where the branch starts when it does not exist yet: the declaring commit
TREE=${1:-../learning}
ANT=benchmarks/results/learning-ant-v1-2026-12-22.json
DECISION=benchmarks/results/humanoid-advantage-2026-12-22
. benchmarks/worktree.sh
worktree "$TREE" learning "$FIXED"
cd "$TREE"
base=$(git merge-base HEAD main)
changed=$(git diff --name-only "$base" HEAD -- . ":(exclude)benchmarks/results" \
  ":(exclude)results/reference/humanoid-advantage-batch" \
  ":(exclude)results/reference/humanoid-advantage-minibatch" | head -1)
if [ -n "$changed" ]; then
  echo "the worktree's code differs from where it branched ($changed …): its runs would not be the declared ones" >&2
  exit 2
fi
if [ -n "${DRY:-}" ]; then
  echo "ready in $PWD at $(git rev-parse --short HEAD)"
  exit 0
fi
test -x .venv/bin/robench || make install
nohup setsid bash -c '
  set -u
  commit() { git add -A -- benchmarks/results 2>/dev/null; git commit -q -m "learning checks: $1" -- benchmarks/results 2>/dev/null && echo "$(date -u +%T) committed: $1"; }
  .venv/bin/python benchmarks/learning.py --robots ant --out '"$ANT"' & job=$!
  while kill -0 $job 2>/dev/null; do sleep 300; commit "Ant v1 as it runs"; done
  wait $job || exit $?
  commit "Ant v1, both sides"
  for arm in batch minibatch; do
    WORKERS=1 benchmarks/run_study.sh suites/humanoid-advantage-$arm.yaml humanoid-advantage-$arm &
  done
  wait -n || exit $?
  wait -n || exit $?
  .venv/bin/python benchmarks/humanoid_advantage.py --out '"$DECISION"'
  commit "the Humanoid decision, six seeds a side"
' > /tmp/learning-checks.log 2>&1 < /dev/null &
echo "learning checks resumed in $PWD (log: /tmp/learning-checks.log)"
