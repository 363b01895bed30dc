#!/bin/sh
# gate-tidy-3.sh - make test: clang-tidy, shard 3 of 4 (every fourth file of
# the gate's list, from file 3), one of the static-analysis gate's tests
# (run-analysis.sh). CPU: about 40 s cold (the four: clang-tidy's whole
# cost), about 1 s with the cache warm.
exec "$(dirname "$0")/run-analysis.sh" clang-tidy --shard 3/4
