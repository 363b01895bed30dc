#!/bin/sh
# test-twin-coverage.sh - the twin's feeder scenarios
# (build/host/tests/twin/test_twin_feeder, which writes the executed flash
# ranges), then the share of the board image's functions and source lines
# they executed, by source directory, for the bootloader and the
# application (whose slot B build of 1.0.1, from the same sources, counts
# for it), with every function of the board's drivers (boards/) never
# executed listed. Fails if the scenarios fail, or if a driver function is
# neither executed nor allowed with its reason in
# tests/twin/coverage-allow.txt. One test, so the check never reads a
# coverage file the scenarios have not written yet. CPU: about 33 s (the
# scenarios 32).
set -u
cd "$(dirname "$0")/../.."
COV=${TWIN_COVERAGE:-build/host/tests/twin/coverage.txt}
FEEDER=build/host/tests/twin/test_twin_feeder
[ -x "$FEEDER" ] || { echo "FAIL: $FEEDER not built (make $FEEDER)"; exit 1; }
rm -f "$COV"
TWIN_COVERAGE=$COV "$FEEDER" || { echo "FAIL: $FEEDER"; exit 1; }
[ -s "$COV" ] || { echo "FAIL: $COV missing: $FEEDER wrote no coverage"; exit 1; }
exec /usr/bin/python3 tests/twin/twin_coverage.py "$COV" build/stm32f405-feeder/boot.elf \
	build/stm32f405-feeder/feeder.elf --also build/stm32f405-feeder/feeder.elf=build/twin-v101/feeder-b.elf \
	--allow tests/twin/coverage-allow.txt --require-drivers
