#!/bin/sh
# gate-static.sh - make test: cppcheck, the findings of the -fanalyzer
# builds (make built them), the stack budgets and the format, one of the
# static-analysis gate's tests (run-analysis.sh). CPU: about 15 s cold.
exec "$(dirname "$0")/run-analysis.sh" cppcheck,fanalyzer,stack,format
