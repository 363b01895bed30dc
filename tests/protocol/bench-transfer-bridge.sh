#!/bin/bash
# bench-transfer-bridge.sh - make bench: the block transfer through host-sim's
# CAN bridge, which paces SLCAN frames at the bus's bit rate (500 kbit/s):
# feederctl upload of a random 32 KiB file into host-sim's scratch target
# (15) over slcan-tcp, in real time. Prints the time and bytes/s feederctl
# reports and checks host-sim got the bytes (a figure, not a pass/fail
# test: a loaded machine makes it slower, not wrong).
set -u
cd "$(dirname "$0")/../.."
HS=build/host/host-sim
FC=build/host/feederctl
tmp=$(mktemp -d)
pid=
trap '[ -n "$pid" ] && kill "$pid" 2>/dev/null; wait 2>/dev/null; rm -rf "$tmp"' EXIT
head -c 32768 /dev/urandom >"$tmp/img.bin"
"$HS" --can slcan-tcp:127.0.0.1:0 --seconds 60 --scratch-out "$tmp/got.bin" >"$tmp/hs.out" 2>&1 &
pid=$!
PORT=
for _ in $(seq 200); do
	PORT=$(sed -n 's/^host-sim: CAN on 127\.0\.0\.1:\([0-9]*\) (slcan-tcp).*/\1/p' "$tmp/hs.out")
	[ -n "$PORT" ] && break
	sleep 0.05
done
[ -n "$PORT" ] || { echo "bench-transfer-bridge: host-sim did not start: $(cat "$tmp/hs.out")"; exit 1; }
"$FC" --can "slcan-tcp:127.0.0.1:$PORT" upload "$tmp/img.bin" --target 15 >"$tmp/out" 2>/dev/null || {
	echo "bench-transfer-bridge: upload failed: $(cat "$tmp/out")"
	exit 1
}
kill -TERM "$pid"
wait "$pid" 2>/dev/null
pid=
cmp -s "$tmp/img.bin" "$tmp/got.bin" || { echo "bench-transfer-bridge: host-sim did not get the bytes"; exit 1; }
echo "block transfer through host-sim's paced bridge (slcan-tcp, 500 kbit/s, real time): $(sed 's/^node 1: upload: //' "$tmp/out")"
