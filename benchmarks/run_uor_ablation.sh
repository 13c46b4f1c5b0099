#!/usr/bin/env bash
# The UOR advantage-rule ablation in the background: both arms' Hopper and Half
# Cheetah trials first (48 of 72, a fifth of the steps), then both arms' Reacher; each store is
# committed every five minutes (run_study.sh), and a rerun resumes from what is committed.
#   nohup benchmarks/run_uor_ablation.sh > results/uor-ablation-run.log 2>&1 &
# Stop it with `pkill -TERM -f "robench run benchmarks/uor-ablation"`, then this script's own
# loop ends with the last arm it started (kill its bash process too to stop at once).
set -u
cd "$(dirname "$0")/.."
study=benchmarks/run_study.sh
first=task=hopper,task=half-cheetah
for rule in weighted group; do
  ONLY=$first "$study" "benchmarks/uor-ablation/$rule.yaml" "uor-ablation-$rule"
done
for rule in weighted group; do
  "$study" "benchmarks/uor-ablation/$rule.yaml" "uor-ablation-$rule"
done
