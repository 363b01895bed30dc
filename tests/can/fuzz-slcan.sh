#!/bin/sh
# fuzz-slcan.sh - run the SLCAN libFuzzer target (tests/can/fuzz_slcan.c).
#
#   tests/can/fuzz-slcan.sh              short run for `make test` (~10 s)
#   tests/can/fuzz-slcan.sh --seconds N  longer run (`make fuzz-slcan`)
#
# Seeds come from tests/can/corpus/slcan/ (read only); inputs the fuzzer
# finds go to build/host/fuzz/corpus-slcan/ and crashes to
# build/host/fuzz/crash-*, so the source tree is never written.
set -eu
cd "$(dirname "$0")/../.."
FUZZER=build/host/fuzz/fuzz_slcan
[ -x "$FUZZER" ] || { echo "FAIL: $FUZZER not built (make $FUZZER; needs clang)"; exit 1; }

if [ "${1:-}" = --seconds ]; then
	limit="-max_total_time=$2"
else
	# Short: a fixed number of runs, capped in time for slow machines.
	limit="-runs=200000 -max_total_time=20"
fi
mkdir -p build/host/fuzz/corpus-slcan
log=build/host/fuzz/fuzz-slcan.log
start=$(date +%s%N)
# shellcheck disable=SC2086
if "$FUZZER" $limit -max_len=512 -print_final_stats=1 \
	-artifact_prefix=build/host/fuzz/ \
	build/host/fuzz/corpus-slcan tests/can/corpus/slcan >"$log" 2>&1; then
	ms=$((($(date +%s%N) - start) / 1000000))
	runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
	echo "PASS: fuzz_slcan: ${runs:-?} inputs in $((ms / 1000)).$((ms % 1000 / 100)) s, no crash"
else
	tail -n 30 "$log"
	echo "FAIL: fuzz_slcan found a crash (see $log and build/host/fuzz/crash-*)"
	exit 1
fi
