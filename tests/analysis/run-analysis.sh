#!/bin/sh
# run-analysis.sh - make test's entry for the static-analysis gate: make
# analyze (tests/analysis/analysis.mk), which fails on any finding not in the
# baselines.
cd "$(dirname "$0")/../.." || exit 2
# Its own make, not the parent's jobserver (make test runs scripts one at a
# time; the inputs are built by then: analysis.mk adds them to test-programs).
MAKEFLAGS= MFLAGS= exec make -s --no-print-directory analyze
