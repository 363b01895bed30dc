#!/bin/sh
# run-analysis.sh - make test's entry for the static-analysis gate: make
# analyze (tests/analysis/analysis.mk), which fails on any finding not in the
# baselines.
cd "$(dirname "$0")/../.." || exit 2
exec make -s --no-print-directory analyze
