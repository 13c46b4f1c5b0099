#!/usr/bin/env bash
# The reproduction's third edition in the background: the round-size arm
# (suites/reduced-round.yaml, 15 trials) first, then the reduced study's new trials
# (suites/reduced.yaml: seeds 8, 10, 12 and k = 5 on Half Cheetah; seed 8 of every task and
# method first). Each store is committed every EVERY seconds (120). Run it from a worktree at a
# fixed commit, with the lock installed there:
#   git worktree add ../study -b study && cd ../study && make install
#   nohup benchmarks/run_reduced_3.sh > results/reduced-3-run.log 2>&1 &
# A rerun resumes: finished trials are skipped, running ones resume from their checkpoints.
set -u
cd "$(dirname "$0")/.."
export EVERY=${EVERY:-120}
benchmarks/run_study.sh suites/reduced-round.yaml reduced-round || exit $?
# the suite file gained 132 trials since its store's plan was written: --replace takes it
REPLACE=1 exec benchmarks/run_study.sh suites/reduced.yaml reduced-2 seed=8
