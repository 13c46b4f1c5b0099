#!/usr/bin/env bash
# The numeric pin's cost: benchmarks/throughput.py on Hopper, before (the commit before the pin,
# checked out at OLD) and after (this checkout), alternated twice in one run so that a shared
# machine's load hits both alike. docs/performance.md ("The numeric pin") holds its figures.
#   benchmarks/pin_cost.sh OLD_WORKTREE [STEPS]
set -eu
cd "$(dirname "$0")/.."
OLD=$1
STEPS=${2:-40960}
PY=${PY:-.venv/bin/python}
for round in 1 2; do
  for side in before after; do
    if [ "$side" = before ]; then dir=$OLD; else dir=.; fi
    echo "== $side (round $round)"
    (cd "$dir" && PYTHONPATH=$PWD "$OLDPWD/$PY" benchmarks/throughput.py --steps "$STEPS" \
      | grep -E "platform|rollout|physics only|ratio|robench PPO|train")
  done
done
