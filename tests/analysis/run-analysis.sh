#!/bin/sh
# run-analysis.sh [TOOLS [--shard K/N]] - make test's entry for the
# static-analysis gate: make analyze (tests/analysis/analysis.mk), which
# fails on any finding not in the baselines. Without arguments every gate
# runs (cppcheck, clang-tidy, gcc -fanalyzer, the stacks, EVA, the format);
# the MISRA addon's counts, information that gates nothing, are make
# analyze's alone. make test runs the gates as separate tests, each on one
# core (AN_JOBS=1), so its runner packs them beside the rest of the suite
# instead of one test holding the critical path: gate-*.sh, each a line
# calling this script with its tools.
cd "$(dirname "$0")/../.." || exit 2
tools=${1:-cppcheck,clang-tidy,fanalyzer,stack,eva,format}
[ $# -gt 0 ] && shift
# Its own make, not the parent's jobserver (the inputs every gate reads are
# built by then: analysis.mk adds them to test-programs; the -fanalyzer
# objects only the gate whose tools read them builds, analysis.mk).
# Debian's python3, as make test's runner (the one on the PATH may be a
# version manager's shim: half a CPU second a call).
py=/usr/bin/python3
[ -x "$py" ] || py=python3
MAKEFLAGS= MFLAGS= AN_JOBS=${AN_JOBS:-1} exec make -s --no-print-directory analyze AN_PYTHON="$py" \
    ANALYZE_FLAGS="--only $tools $*"
