#!/bin/sh
# gate-tidy-2.sh - make test: clang-tidy, shard 2 of 2 (half the gate's
# files by their expected cost, analyze.py --shard), one of the
# static-analysis gate's tests (run-analysis.sh). CPU: about 23 s cold (the
# two: clang-tidy's whole cost), about 1 s with the cache warm.
exec "$(dirname "$0")/run-analysis.sh" clang-tidy --shard 2/2
