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
tests/vm/run-in-vm.sh "$@" --bin "$BIN" - <<'VM'
# --- runs inside the VM (busybox sh) ---
set -u
fail() { echo "FAIL: $*"; exit 1; }
# every wait below: a budget on the host times the VM's slowdown (tests/vm/README.md)
S=${VM_SLOWDOWN:-1}
# Waits until $1 raw sockets are registered on vcan0 (a receiver that is
# not yet listening would miss the frames).
listeners() {
	i=0
	until [ "$(grep -c '^ *vcan0 .* raw$' /proc/net/can/rcvlist_all)" -ge "$1" ]; do
		i=$((i + 1)); [ "$i" -le $((100 * S)) ] || fail "no listener on vcan0"
		sleep 0.05
	done
}
# Waits until file $1 has a line $2.
wait_line() {
	i=0
	until grep -qx "$2" "$1" 2>/dev/null; do
		i=$((i + 1)); [ "$i" -le $((100 * S)) ] || { cat "$1"; fail "no '$2' from can-vm-test"; }
		sleep 0.05
	done
}

echo "== 1. can_port -> candump"
timeout $((10 * S)) candump -n 4 -L vcan0 >/tmp/dump &
dump=$!
listeners 1
can-vm-test send vcan0 || fail "can-vm-test send"
wait "$dump" || fail "candump got fewer than 4 frames"
sed 's/^([0-9.]*) /candump: /' /tmp/dump
for want in "vcan0 123#DEADBEEF" "vcan0 7FF#R2" "vcan0 000#" "vcan0 1ABCDEF0#0102030405060708"; do
	grep -q " $want\$" /tmp/dump || fail "candump did not see '$want'"
done

echo "== 2. cansend -> can_port, with filters"
can-vm-test recv vcan0 >/tmp/rx 2>&1 &
rx=$!
wait_line /tmp/rx ready
# dropped: 0x200, extended, 0x322, 0x1FF; passed: 105, 321 (RTR), 10A, 10F
for f in 200#11 105#AA 12345678#00 321#R 322#00 1FF#01 10A#0102030405060708 10F#FF; do
	cansend vcan0 "$f" || fail "cansend $f"
done
wait_line /tmp/rx ready2
for f in 105#01 321#02 200#22; do
	cansend vcan0 "$f" || fail "cansend $f"
done
wait "$rx"; st=$?
cat /tmp/rx
[ "$st" -eq 0 ] || fail "can-vm-test recv"

echo "== 3. errors"
ip link set vcan0 down || fail "ip link set vcan0 down"
can-vm-test errors vcan0; st=$?
ip link set vcan0 up
[ "$st" -eq 0 ] || fail "can-vm-test errors"
echo "all socketcan checks passed"
VM
rc=$?
ms=$((($(date +%s%N) - start) / 1000000))
if [ "$rc" -eq 0 ]; then
	echo "PASS: socketcan transport in the VM ($((ms / 1000)).$((ms % 1000 / 100)) s)"
else
	echo "FAIL: socketcan transport in the VM (exit status $rc)"
fi
exit "$rc"
