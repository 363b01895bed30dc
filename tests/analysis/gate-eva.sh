#!/bin/sh
# gate-eva.sh - make test: Frama-C EVA on the tick path against
# eva-alarms.txt, one of the static-analysis gate's tests (run-analysis.sh).
# CPU: about 10 s cold.
exec "$(dirname "$0")/run-analysis.sh" eva
