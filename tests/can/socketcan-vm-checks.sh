# socketcan-vm-checks.sh - the socketcan:IFACE transport's checks, run inside the
# test VM (busybox sh; tests/vm/run-in-vm.sh) with can-vm-test in /bin:
# tests/can/test-socketcan-vm.sh alone, and tests/e2e/test-socketcan-vm.sh
# in its VM boot before its own checks (make test: one boot for both).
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
