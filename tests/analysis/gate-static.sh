#!/bin/sh
# gate-static.sh - make test: cppcheck, the findings of the -fanalyzer
# builds (its make builds them: only this gate reads them), the stack
# budgets and the format, one of the static-analysis gate's tests
# (run-analysis.sh). CPU: about 40 s cold, 26 of it the -fanalyzer builds.
exec "$(dirname "$0")/run-analysis.sh" cppcheck,fanalyzer,stack,format
