#!/bin/bash
# test-vcan-smoke.sh - smoke test of the VM harness: boot the VM, send one
# CAN frame on vcan0 with cansend and check that candump received it.
#
# Usage: tests/vm/test-vcan-smoke.sh [run-in-vm.sh options, e.g. --cache DIR]
# Prints one final PASS/FAIL line; exits 0 on success.

set -eu

HERE=$(cd "$(dirname "$0")" && pwd)

set +e
"$HERE/run-in-vm.sh" "$@" - <<'EOF'
# --- runs inside the VM (busybox sh) ---
set -u
# candump exits after one frame (-n 1); timeout stops it if none arrives.
# waits: a budget on the host times the VM's slowdown (README.md, VM_SLOWDOWN)
S=${VM_SLOWDOWN:-1}
timeout $((20 * S)) candump -n 1 vcan0 >/tmp/out &
dump=$!

# Wait until candump's raw socket is registered on vcan0, otherwise the
# frame could be sent before anyone listens.
i=0
until grep -q '^ *vcan0 .* raw$' /proc/net/can/rcvlist_all; do
	i=$((i + 1))
	if [ "$i" -gt $((100 * S)) ]; then
		echo "candump did not start listening on vcan0" >&2
		exit 1
	fi
	sleep 0.1
done

cansend vcan0 123#DEADBEEF || { echo "cansend failed" >&2; exit 1; }
wait "$dump" || { echo "candump failed or timed out" >&2; exit 1; }

echo "candump: $(cat /tmp/out)"
# Expected: "  vcan0  123   [4]  DE AD BE EF"
grep -Eq '^ *vcan0 +123 +\[4\] +DE AD BE EF *$' /tmp/out || {
	echo "unexpected frame received" >&2
	exit 1
}
EOF
rc=$?
set -e

if [ "$rc" -eq 0 ]; then
	echo "PASS: vcan smoke test (123#DEADBEEF sent and received on vcan0 in the VM)"
else
	echo "FAIL: vcan smoke test (run-in-vm.sh exit status $rc)"
fi
exit "$rc"
