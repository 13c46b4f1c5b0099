#!/usr/bin/env bash
# suites/reduced-first.yaml (the first edition) in the background, Hopper and Half Cheetah first, Reacher (the longest)
# last; the store is committed every five minutes (see run_study.sh).
#   nohup benchmarks/run_reduced.sh > results/reduced-run.log 2>&1 &
exec "$(dirname "$0")/run_study.sh" suites/reduced-first.yaml reduced task=hopper,task=half-cheetah
