#!/bin/bash
# test-socketcan-vm.sh - SocketCAN for real: one boot of the test VM
# (tests/vm/run-in-vm.sh, ~6 s) in which the static host-sim runs on vcan0
# (--can socketcan:vcan0) and is driven
#   1. by can-utils: cansend SetParam (cmd_timeout_ms 0), SetDrive/Enable, candump sees the CommandAcks,
#      the periodic Heartbeat (0x030) and Status (0x033); a bad frame is
#      answered CommandReject (0x031 02 02); frames for node 2 get nothing;
#      the kernel holds host-sim's CAN_RAW filters (node 1 and broadcast
#      commands only);
#   2. by feederctl --can socketcan:vcan0 (static): status until the
#      estimated speed settles near 6.8 mm/s, get/set-param, a rejection,
#      scan, stop.
# Before them, in the same boot, the socketcan:IFACE transport's own checks
# (tests/can/socketcan-vm-checks.sh, can-vm-test against can-utils: what
# tests/can/test-socketcan-vm.sh runs in a boot of its own), reported on a
# line of their own: make test runs them here, one VM boot for both.
# Usage: tests/e2e/test-socketcan-vm.sh [run-in-vm.sh options]
# Needs build/host/static/host-sim and build/host/static/feederctl (make
# test-programs) and the VM's packages (tests/vm/README.md).
#
# Every wait inside the VM is a budget on this host times VM_SLOWDOWN (the
# VM's speed, measured at boot by tests/vm/vm-init.sh): under TCG on a
# loaded two-core machine host-sim's start-up alone (the model's
# coefficients and beam modes, ~0.6 s here) took more than the 5 s the
# test used to allow, and printed nothing in time. A slow machine now gives
# a slower pass.
set -u
cd "$(dirname "$0")/../.."
HS=build/host/static/host-sim
FC=build/host/static/feederctl
CVT=build/host/tests/can/can-vm-test
for b in "$HS" "$FC" "$CVT"; do
	[ -x "$b" ] || { echo "FAIL: $b not built (make $b)"; exit 1; }
done

start=$(date +%s%N)
tests/vm/run-in-vm.sh --timeout 900 "$@" --bin "$HS" --bin "$FC" --bin "$CVT" --file model/params/chao2007.ini:/vm/params.ini \
	--file tests/can/socketcan-vm-checks.sh:/vm/can-checks.sh tests/e2e/socketcan-vm-steps.sh
rc=$?
ms=$((($(date +%s%N) - start) / 1000000))
if [ "$rc" -eq 0 ]; then
	echo "PASS: host-sim on vcan0 with can-utils and feederctl in the VM ($((ms / 1000)).$((ms % 1000 / 100)) s)"
else
	echo "FAIL: host-sim on vcan0 in the VM (exit status $rc)"
fi
exit "$rc"
