#!/bin/bash
# test_qemu_update.sh - issue 10's update end to end under QEMU, the
# bootloader and the application over SLCAN (QEMU's USART1 on TCP) with
# feederctl, every step printed:
#   1. version N (the factory image, slot A) runs; node id 5, vmax_dV 2000
#      saved (configuration sectors, kept across updates);
#   2. a corrupted file (its CRC: exit 2) and a file for another board
#      (stm32f405-feeder: exit 1) are refused before anything is sent;
#   3. (the saved node id takes effect at this step's reset: from then on
#      node 5) an image that never confirms (FW_TEST_STALL_BEFORE_CONFIRM) is
#      flashed into slot B while A runs: it starts on trial, stalls where it
#      would confirm, the watchdog resets the board, the bootloader rejects
#      it and N runs again from A. (Order: QEMU's slot A is read-only flash,
#      so an image can only be written into B, and only while A runs; the
#      stalling image therefore goes first, N+1 last.)
#   4. N+1 (the same firmware, VERSION=1.0.1) is flashed into B: it starts,
#      confirms itself, reports 1.0.1, and keeps the node id and the limit;
#   5. with N+1 running from B the only other slot is read-only: a flash is
#      refused (slot-read-only), nothing is sent.
# Needs (built if missing, ~1.5 min each): build/qemu-netduinoplus2,
# build/qemu-v101 (VERSION=1.0.1), build/qemu-stall (the stalling test
# build), build/stm32f405-feeder/feeder.update, build/host/feederctl.
# Slow: each flash takes ~80 s under QEMU (SLCAN through the emulated
# USART, lossy: frames are resent).
set -u
cd "$(dirname "$0")/../.."
FC=build/host/feederctl
Q=build/qemu-netduinoplus2
N1=build/qemu-v101
ST=build/qemu-stall
[ -e $Q/boot.elf ] && [ -e $Q/feeder-factory.bin ] || make -j2 firmware BOARD=qemu-netduinoplus2 >/dev/null || exit 1
[ -e $N1/feeder.update ] || make -j2 firmware BOARD=qemu-netduinoplus2 VERSION=1.0.1 FW_OUT=$N1 >/dev/null || exit 1
[ -e $ST/feeder.update ] || make -j2 firmware BOARD=qemu-netduinoplus2 VERSION=1.0.2-stall \
	FW_EXTRA_CFLAGS=-DFW_TEST_STALL_BEFORE_CONFIRM FW_OUT=$ST >/dev/null || exit 1
[ -e build/stm32f405-feeder/feeder.update ] || make -j2 firmware BOARD=stm32f405-feeder >/dev/null || exit 1
[ -x $FC ] || { echo "FAIL: $FC not built"; exit 1; }
PY=/usr/bin/python3
tmp=$(mktemp -d)
qpid=
cleanup() {
	[ -n "$qpid" ] && kill "$qpid" 2>/dev/null
	wait 2>/dev/null
	rm -rf "$tmp"
}
trap cleanup EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
pass() { echo "PASS: $*"; }
port() { $PY -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
SER=$(port)
qemu-system-arm -M netduinoplus2 -nographic -kernel $Q/boot.elf \
	-device "loader,file=$Q/feeder-factory.bin,addr=0x08020000,force-raw=on" -icount shift=3,sleep=off \
	-serial "tcp:127.0.0.1:$SER,server,nowait" -monitor none >"$tmp/qemu.out" 2>&1 &
qpid=$!
NODE=1
# fc ARGS: feederctl on node $NODE, output in $tmp/out, $tmp/err (retried
# while QEMU's adapter does not answer yet); feederctl's exit status
fc() {
	local rc
	for _ in $(seq 20); do
		"$FC" --can "slcan-tcp:127.0.0.1:$SER" --timeout-ms 5000 --node "$NODE" "$@" >"$tmp/out" 2>"$tmp/err"
		rc=$?
		if [ "$rc" -eq 4 ] && grep -q "no reply to 'V'\|connect" "$tmp/err"; then
			sleep 0.5
			continue
		fi
		return "$rc"
	done
	return "$rc"
}
step() { echo "---- $*"; }
show() { sed 's/^/    /' "$tmp/out"; }
app_info() {
	for _ in $(seq 30); do
		fc info && grep -q ": slot A" "$tmp/out" && return 0
		sleep 0.5
	done
	return 1
}

step "1. version N runs from slot A; node id 5 and vmax_dV 2000 saved"
app_info && show
grep -q "slot A: confirmed, version 0.0.0-dev, .*running, read-only" "$tmp/out" && grep -q "slot B: .*update target" "$tmp/out" &&
	pass "N (0.0.0-dev) runs from A, B is the target"
fc set-param vmax_dV 2000 && fc set-param node_id 5 && fc save && pass "vmax_dV 2000, node_id 5 saved (effective after the next reset)"

step "2. refused before anything is sent"
cp $N1/feeder.update "$tmp/corrupt.update"
printf '\x55' | dd of="$tmp/corrupt.update" bs=1 seek=4000 conv=notrunc 2>/dev/null
fc flash "$tmp/corrupt.update"
rc=$?
[ "$rc" -eq 2 ] && grep -q "corrupted" "$tmp/err" && pass "a corrupted file: exit 2: $(cat "$tmp/err")"
fc flash build/stm32f405-feeder/feeder.update
rc=$?
[ "$rc" -eq 1 ] && grep -q "is for board stm32f405-feeder" "$tmp/out" && pass "a file for another board: exit 1: $(cat "$tmp/out")"
fc info && grep -q "slot B: empty" "$tmp/out" && pass "slot B untouched"

step "3. an image that never confirms, into B while A runs"
t0=$(date +%s)
fc flash $ST/feeder.update
rc=$?
show
NODE=5 # the saved node id took effect at the reset
app_info && show
# (feederctl waits for node 1 after the reset, which now answers as node 5:
# exit 3, no answer; the node's own slots then say what happened)
if [ "$rc" -eq 3 ] && grep -q "slot A: confirmed, version 0.0.0-dev, .*running" "$tmp/out" &&
	grep -q "slot B: rejected, version 1.0.2-stall" "$tmp/out"; then
	pass "the stalling image: on trial, watchdog reset, rejected; N runs again from A ($(( $(date +%s) - t0 )) s)"
else
	fail "the stalling image: rc $rc; $(cat "$tmp/out" "$tmp/err")"
fi
fc diag && grep -i "reset" "$tmp/out" | head -2 | sed 's/^/    /'

step "4. N+1 into B: starts, confirms, keeps the configuration"
t0=$(date +%s)
fc flash $N1/feeder.update
rc=$?
show
if [ "$rc" -eq 0 ] && grep -q "firmware 1.0.1 runs from slot B (image 1.0.1, confirmed)" "$tmp/out"; then
	pass "N+1 runs from B, confirmed ($(( $(date +%s) - t0 )) s)"
else
	fail "N+1: rc $rc; $(cat "$tmp/out" "$tmp/err")"
fi
fc info --json && show
$PY -c 'import json,sys; j=json.load(open(sys.argv[1])); assert j["version"]=="1.0.1" and j["active_slot"]=="B" and j["slots"][1]["state"]=="confirmed", j' "$tmp/out" &&
	pass "info --json: version 1.0.1, active slot B, confirmed"
fc get vmax_dV && grep -q "vmax_dV = 2000" "$tmp/out" && pass "node id 5 and vmax_dV 2000 kept: $(cat "$tmp/out")"

step "5. N+1 runs from B: the other slot (A) is read-only under QEMU"
fc flash $N1/feeder.update
rc=$?
[ "$rc" -eq 1 ] && grep -q "slot-read-only" "$tmp/out" && pass "flash refused: $(cat "$tmp/out")"

if [ "$failures" -ne 0 ]; then
	echo "FAIL: test_qemu_update: $failures failure(s)"
	exit 1
fi
echo "PASS: test_qemu_update"
