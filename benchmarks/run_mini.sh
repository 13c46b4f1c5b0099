#!/usr/bin/env bash
# suites/mini.yaml (suite name mini-v2; results/reference/mini holds the first run) in the
# background; the store is committed every five minutes (see run_study.sh).
#   nohup benchmarks/run_mini.sh > results/mini-run.log 2>&1 &
exec "$(dirname "$0")/run_study.sh" suites/mini.yaml "${SUITE:-mini-v2}"
