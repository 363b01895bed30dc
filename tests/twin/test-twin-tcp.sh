#!/bin/sh
# test-twin-tcp.sh - build/host/twin serving the shipped image's bxCAN as
# SLCAN over TCP, real-time paced, as `make twin` runs it: feederctl and
# python-can talk to the board's own CAN driver.
#   1. feederctl info: the application, slot A confirmed and running
#   2. feederctl set 150 V / 250 Hz, start, status (running, the amplitude
#      of the drive), stop
#   3. python-can (Debian's python3-can, slcan over socket://): a Heartbeat
#      from node 1, and DeviceInfo page 0 (tick 40000 Hz) for an InfoRequest
#   4. SIGTERM: the twin stops at once and says how far it ran
# The waits are generous (feederctl --timeout-ms 10000): the twin keeps to
# the wall clock only as far as a loaded machine lets it.
set -u
cd "$(dirname "$0")/../.."
TWIN=build/host/twin
FC=build/host/feederctl
HEX=build/stm32f405-feeder/flash-all.hex
for f in "$TWIN" "$FC" "$HEX"; do
	[ -e "$f" ] || { echo "FAIL: $f not built"; exit 1; }
done
tmp=$(mktemp -d)
pid=
cleanup() {
	[ -n "$pid" ] && kill "$pid" 2>/dev/null
	wait 2>/dev/null
	rm -rf "$tmp"
}
trap cleanup EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
pass() { echo "PASS: $*"; }

"$TWIN" --hex "$HEX" --port 0 --seconds 300 >"$tmp/out" 2>"$tmp/err" &
pid=$!
port=
for i in $(seq 1 100); do
	port=$(sed -n 's/^twin: stm32f405-feeder, SLCAN on 127\.0\.0\.1:\([0-9]*\) .*/\1/p' "$tmp/out")
	[ -n "$port" ] && break
	sleep 0.1
done
[ -n "$port" ] || { fail "the twin printed no port: $(cat "$tmp/out" "$tmp/err")"; exit 1; }
CAN="--can slcan-tcp:127.0.0.1:$port --timeout-ms 10000"

# The bootloader's window and the application's start take 0.6 s of the
# board's time, which a loaded machine stretches without bound, and a
# request sent while the bootloader hands over to the application is lost
# as on a real bus (the bxCAN is set up again). So ask until the
# application answers (at most 60 times, 1 s each), not after a guess.
i=0
while [ $i -lt 60 ]; do
	# shellcheck disable=SC2086
	"$FC" --can slcan-tcp:127.0.0.1:$port --timeout-ms 1000 info >"$tmp/info" 2>&1 &&
		grep -q 'slot A: confirmed.*running' "$tmp/info" && break
	i=$((i + 1))
done
# shellcheck disable=SC2086
if "$FC" $CAN info >"$tmp/info" 2>&1; then
	grep -q 'firmware 0.0.0-dev on stm32f405-feed' "$tmp/info" && grep -q 'slot A: confirmed.*running' "$tmp/info" &&
		pass "feederctl info: $(head -1 "$tmp/info") (after $i early asks)" || fail "feederctl info: $(cat "$tmp/info")"
else
	fail "feederctl info: $(cat "$tmp/info")"
fi

# shellcheck disable=SC2086
{ "$FC" $CAN set-param cmd_timeout_ms 0 && "$FC" $CAN set --voltage 150 --freq 250 && "$FC" $CAN start; } \
	>"$tmp/set" 2>&1 || fail "set and start: $(cat "$tmp/set")"
sleep 2
# shellcheck disable=SC2086
"$FC" $CAN status >"$tmp/status" 2>&1
amp=$(sed -n 's/.*amplitude \([0-9.]*\) um.*/\1/p' "$tmp/status" | head -1)
if grep -q 'running.*150.0 V 250.00 Hz' "$tmp/status" && [ -n "$amp" ] &&
	awk -v a="$amp" 'BEGIN { exit !(a > 15 && a < 19) }'; then
	pass "feederctl status: $(head -1 "$tmp/status")"
else
	fail "feederctl status: $(cat "$tmp/status")"
fi
# shellcheck disable=SC2086
"$FC" $CAN stop >"$tmp/stop" 2>&1 && grep -q 'stop: accepted' "$tmp/stop" && pass "feederctl stop" ||
	fail "feederctl stop: $(cat "$tmp/stop")"

/usr/bin/python3 - "$port" >"$tmp/py" 2>&1 <<'EOF'
import sys
import time
import can
port = sys.argv[1]
bus = can.Bus(interface="slcan", channel=f"socket://127.0.0.1:{port}", bitrate=500000, sleep_after_open=0)
try:
    hb = None
    end = time.time() + 10
    while time.time() < end and hb is None:
        m = bus.recv(1.0)
        if m is not None and m.arbitration_id == (1 << 5 | 0x10):
            hb = m
    if hb is None:
        print("FAIL: no Heartbeat from node 1")
        sys.exit(1)
    print(f"PASS: python-can: Heartbeat from node 1, state {hb.data[0]}, counter {hb.data[4]}")
    bus.send(can.Message(arbitration_id=1 << 5 | 0x0B, data=[0], is_extended_id=False))
    end = time.time() + 10
    while time.time() < end:
        m = bus.recv(1.0)
        if m is not None and m.arbitration_id == (1 << 5 | 0x19) and m.data[0] == 0:
            tick = int.from_bytes(m.data[1:5], "little")
            ok = tick == 40000 and m.data[6] == 1 and m.data[7] == 0
            print(("PASS" if ok else "FAIL") + f": python-can: DeviceInfo identity: tick {tick} Hz, board {m.data[6]}, mode {m.data[7]}")
            sys.exit(0 if ok else 1)
    print("FAIL: python-can: no DeviceInfo page 0")
    sys.exit(1)
finally:
    bus.shutdown()
EOF
rc=$?
cat "$tmp/py"
[ $rc -eq 0 ] || failures=$((failures + 1))

kill -TERM "$pid"
wait "$pid"
rc=$?
pid=
if [ $rc -eq 0 ] && grep -q 'twin: [0-9.]* s of virtual time' "$tmp/out"; then
	pass "SIGTERM: $(grep 'of virtual time' "$tmp/out")"
else
	fail "the twin on SIGTERM: exit $rc, $(cat "$tmp/out" "$tmp/err")"
fi
[ "$failures" -eq 0 ] && echo "test-twin-tcp: all passed" || echo "test-twin-tcp: $failures failed"
[ "$failures" -eq 0 ]
