#!/usr/bin/env bash
# The reduced study's second edition in the background: suites/reduced.yaml, seed 2
# of every task and method first (a first look at the whole study), then the rest, then the
# budget arm suites/reduced-budget.yaml. Each store is committed every EVERY seconds (120).
#   nohup benchmarks/run_reduced_2.sh > results/reduced-2-run.log 2>&1 &
# A rerun resumes: finished trials are skipped, running ones resume from their checkpoints.
set -u
cd "$(dirname "$0")/.."
export EVERY=${EVERY:-120}
benchmarks/run_study.sh suites/reduced.yaml reduced-2 seed=2 || exit $?
exec benchmarks/run_study.sh suites/reduced-budget.yaml reduced-budget
