#!/bin/bash
# bench-transfer-bridge.sh - make bench: the block transfer through host-sim's
# CAN bridge, which paces SLCAN frames at the bus's bit rate (500 kbit/s):
# feederctl upload of a random 32 KiB file into host-sim's scratch target
# (15) over slcan-tcp, in real time. Prints the time and bytes/s feederctl
# reports and checks host-sim got the bytes (a figure, not a pass/fail
# test: a loaded machine makes it slower, not wrong).
. "$(dirname "$0")/../lib/lib.sh"
tmp=$T
head -c 32768 /dev/urandom >"$tmp/img.bin"
tl_host_sim hs --seconds 60 --scratch-out "$tmp/got.bin" || exit 1
"$FC" --can "$CAN" upload "$tmp/img.bin" --target 15 >"$tmp/out" 2>/dev/null || {
	echo "bench-transfer-bridge: upload failed: $(cat "$tmp/out")"
	exit 1
}
tl_stop hs
cmp -s "$tmp/img.bin" "$tmp/got.bin" || { echo "bench-transfer-bridge: host-sim did not get the bytes"; exit 1; }
echo "block transfer through host-sim's paced bridge (slcan-tcp, 500 kbit/s, real time): $(sed 's/^node 1: upload: //' "$tmp/out")"
