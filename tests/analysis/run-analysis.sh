#!/bin/sh
# run-analysis.sh - make test's entry for the static-analysis gate: make
# analyze (tests/analysis/analysis.mk), which fails on any finding not in the
# baselines. Every gate runs (cppcheck, clang-tidy, gcc -fanalyzer, the
# stacks, EVA, the format); the MISRA addon's counts, information that
# gates nothing, are make analyze's alone.
cd "$(dirname "$0")/../.." || exit 2
# Its own make, not the parent's jobserver (the inputs are built by then:
# analysis.mk adds them to test-programs).
MAKEFLAGS= MFLAGS= exec make -s --no-print-directory analyze ANALYZE_FLAGS="--only cppcheck,clang-tidy,fanalyzer,stack,eva,format"
