#!/bin/bash
# test-socketcan-vm.sh - the socketcan:IFACE transport for real: one boot of
# the test VM (tests/vm/run-in-vm.sh, ~6 s) running can-vm-test (static,
# tests/can/can_vm_test.c) against can-utils on vcan0:
#   1. frames sent through can_port are seen by candump;
#   2. frames sent by cansend are received through can_port, and those
#      outside the acceptance filters are dropped (then new filters);
#   3. clear errors for a missing interface and a down one.
#
# Usage: tests/can/test-socketcan-vm.sh [run-in-vm.sh options]
# Needs: make build/host/tests/can/can-vm-test; the VM's packages
# (tests/vm/README.md). Prints one PASS/FAIL line; exits 0 on success.
set -u
cd "$(dirname "$0")/../.."
BIN=build/host/tests/can/can-vm-test
[ -x "$BIN" ] || { echo "FAIL: $BIN not built (make $BIN)"; exit 1; }

start=$(date +%s%N)
tests/vm/run-in-vm.sh "$@" --bin "$BIN" tests/can/socketcan-vm-checks.sh
rc=$?
ms=$((($(date +%s%N) - start) / 1000000))
if [ "$rc" -eq 0 ]; then
	echo "PASS: socketcan transport in the VM ($((ms / 1000)).$((ms % 1000 / 100)) s)"
else
	echo "FAIL: socketcan transport in the VM (exit status $rc)"
fi
exit "$rc"
