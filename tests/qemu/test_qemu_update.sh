#!/bin/bash
# test_qemu_update.sh - signed updates end to end under QEMU, the bootloader
# and the application over SLCAN (QEMU's USART1 on TCP), every step printed.
# The flashing is `feederctl flash`; the checks of each step are made with
# python-can (slcan over socket://, frames decoded with
# firmware/proto/feeder.dbc through canmatrix: tests/qemu/qemu_update_check.py),
# one client after the other (QEMU's chardev takes one at a time). Key K1 is
# the build's (the development key, build/keys/), K2 one made here.
#   1. a bootloader with key K1 runs 9.9.0 (security counter 1) from slot A:
#      DeviceInfo says the key id and the counter (the bootloader raised it to
#      the confirmed factory image's); node id 5, vmax_dV 2000 and a
#      coefficient set (id 77) stored;
#   2. an image signed with K2 (9.9.2's, signed again by K2): feederctl flash
#      refuses it before it sends a byte ("signed by another key (file K2,
#      node K1)"), and sent raw (feederctl upload --target 2) the node
#      refuses its first block (signature): slot B untouched, 9.9.0 runs on;
#   3. into the bootloader (boot-stay): it answers at the stored node id 5,
#      not 1; from there 9.9.2 (counter 2, K1) into slot B and a reset: it
#      starts on trial, confirms from B; the minimum counter is now 2 and A's
#      9.9.0 (counter 1) reads rejected: nothing can roll back to it;
#   4. 9.9.2 at counter 1 (K1; its files signed again with the lower
#      counter, mkimage resign --counter): feederctl refuses it for its
#      counter ("security counter 1 below the node's 2"), and sent raw the
#      node refuses its first block (security-counter), not for a read-only
#      slot: the target is slot A, writable;
#   5. 9.9.4 (counter 2) goes into A: feederctl names the slot and the
#      version it erases before the first erase, the image starts on trial
#      and confirms from A;
#   6. the stored parameters and the set survived all of it (node id 5,
#      vmax_dV 2000, set 77), `info --json` says key_id and
#      security_counter.
# Builds each variant once (FW_OUT=build/qemu-s99N, skipped when present):
# 9.9.0 (with its bootloader and factory image), 9.9.2, 9.9.4; the K2 file
# and the counter-1 file are 9.9.2's signed again (mkimage resign), not
# other builds (only their headers and signatures are under test).
# Needs build/host/{feederctl,feeder-model,mkimage}; /usr/bin/python3 with
# python3-can and python3-canmatrix; openssl.
# Two flashes of a ~51 KiB image (QEMU's emulated USART is the limit:
# ~1 500 bytes/s unloaded); no sleep polls a state: every wait is for a
# frame (feederctl's and qemu_update_check.py's retries are bounded).
set -u
cd "$(dirname "$0")/../.." || exit 1
FC=build/host/feederctl
FM=build/host/feeder-model
MK=build/host/mkimage
B=qemu-netduinoplus2
build() { # build DIR VERSION COUNTER TARGETS...: one build of a variant (make
	# test-programs has built them: tests/qemu/qemu-tests.mk, qemu-variants)
	local d=$1 v=$2 c=$3
	shift 3
	[ -e "$d/feeder.update" ] && return 0
	echo "---- build: $d (VERSION=$v SECURITY_COUNTER=$c)"
	make -s BOARD=$B FW_OUT="$d" VERSION="$v" SECURITY_COUNTER="$c" "$@" >/dev/null || exit 1
}
S0=build/qemu-s990 S2=build/qemu-s992 S4=build/qemu-s994
build $S0 9.9.0 1 $S0/boot.elf $S0/feeder-factory.bin $S0/feeder.update
build $S2 9.9.2 2 $S2/feeder.update $S2/feeder-b.bin $S2/feeder.bin
build $S4 9.9.4 2 $S4/feeder.update
for b in $FC $FM $MK; do [ -x $b ] || { echo "FAIL: $b not built (make $b)"; exit 1; }; done
PY=/usr/bin/python3
tmp=$(mktemp -d)
qpid=
cleanup() {
	[ -n "$qpid" ] && kill "$qpid" 2>/dev/null
	[ -n "${CHK_PID:-}" ] && kill "$CHK_PID" 2>/dev/null
	wait 2>/dev/null
	rm -rf "$tmp"
}
trap cleanup EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
pass() { echo "PASS: $*"; }
step() { echo "---- $*"; }

# K2 and the file it signs: 9.9.2's update, signed again (the same bytes)
(umask 077 && openssl genpkey -algorithm ed25519 -out "$tmp/k2.pem") || exit 1
$MK resign $S2/feeder.update --key "$tmp/k2.pem" -o "$tmp/k2.update" >/dev/null || exit 1
$MK resign $S2/feeder-b.bin --key "$tmp/k2.pem" -o "$tmp/k2-b.bin" >/dev/null || exit 1
# 9.9.2's files with security counter 1 (K1): below the node's 2 after step 3
$MK resign $S2/feeder.update --key build/keys/dev-ed25519.pem --counter 1 -o "$tmp/c1.update" >/dev/null || exit 1
$MK resign $S2/feeder.bin --key build/keys/dev-ed25519.pem --counter 1 -o "$tmp/c1.bin" >/dev/null || exit 1
K1=$($MK key-id --key build/keys/dev-ed25519.pem)
K2=$($MK key-id --key "$tmp/k2.pem")
echo "K1 (the build's development key) $K1, K2 (made here) $K2"

port() { $PY -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'; }
SER=$(port)
qemu-system-arm -M netduinoplus2 -nographic -kernel $S0/boot.elf \
	-device "loader,file=$S0/feeder-factory.bin,addr=0x08020000,force-raw=on" -icount shift=3,sleep=off \
	-serial "tcp:127.0.0.1:$SER,server,nowait,nodelay" -monitor none >"$tmp/qemu.out" 2>&1 &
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
			continue
		fi
		return "$rc"
	done
	return "$rc"
}
ok() {
	local what=$1
	shift
	local rc=0
	"$@" || rc=$?
	[ "$rc" -eq 0 ] && pass "$what: $(tr '\n' ' ' <"$tmp/out")" || fail "$what: exit $rc: $(cat "$tmp/out" "$tmp/err")"
}
# check ARGS: the node checked with python-can (its lines printed), by one
# qemu_update_check.py --serve for the whole test: python-can and the DBC
# loaded once, not per check (~1 s each, through which QEMU burns a core)
coproc CHK { exec $PY tests/qemu/qemu_update_check.py --serve 2>&1; }
check() {
	echo "  python-can: qemu_update_check.py $*"
	local rc=99 line
	: >"$tmp/check"
	echo "--port $SER $*" >&"${CHK[1]}"
	while IFS= read -r -t 300 line <&"${CHK[0]}"; do
		case $line in "@@rc "*) rc=${line#@@rc }; break ;; esac
		echo "$line" >>"$tmp/check"
	done
	sed 's/^/  /' "$tmp/check"
	[ "$rc" = 99 ] && echo "  qemu_update_check.py --serve gave no status (ended?)"
	[ "$rc" -eq 0 ] || fail "python-can checks ($*)"
	return "$rc"
}
show() { sed 's/^/    /' "$tmp/out" "$tmp/err"; }
# a raw image sent as it is (no host-side checks): the node's own refusal
raw() { # raw FILE REASON WHAT
	fc upload "$1" --target 2
	local rc=$?
	[ "$rc" -eq 1 ] && grep -q "write, $2" "$tmp/err" && pass "$3: the node refused the first block ($2), exit 1" ||
		fail "$3 sent raw: exit $rc (want 1, write, $2): $(cat "$tmp/out" "$tmp/err")"
}

step "1. K1's bootloader runs 9.9.0 (counter 1) from slot A; node id 5, vmax_dV 2000, set 77 stored"
check --node 1 --print-tick --version 9.9.0 --running A --slot A=confirmed:9.9.0 --slot B=empty \
	--key-id "$K1" --security-counter 1
TICK=$(sed -n 's/^tick_hz //p' "$tmp/check")
fc set-param vmax_dV 2000 && fc set-param node_id 5 && fc save &&
	pass "vmax_dV 2000, node_id 5 saved (effective after the next reset)" || fail "set-param/save: $(cat "$tmp/out" "$tmp/err")"
"$FM" codegen --params model/params/chao2007.ini --tick-hz "${TICK:-0}" --blob "$tmp/set.bin" --set-id 77 --json >"$tmp/cg.json" ||
	fail "feeder-model codegen --tick-hz ${TICK:-?} --set-id 77"
SETCRC=$($PY -c 'import json, sys; print("0x%08X" % json.load(open(sys.argv[1]))["set_crc"])' "$tmp/cg.json")
ok "upload-coeffs of set 77 (CRC $SETCRC)" fc upload-coeffs "$tmp/set.bin"
ok "use-stored-coeffs" fc use-stored-coeffs

step "2. an image signed with K2: refused, 9.9.0 keeps running"
fc flash "$tmp/k2.update"
rc=$?
show
[ "$rc" -eq 1 ] && grep -q "signed by another key (file $K2, node $K1)" "$tmp/out" "$tmp/err" &&
	pass "feederctl flash: refused before a byte was sent (exit 1)" || fail "K2's file: exit $rc"
raw "$tmp/k2-b.bin" signature "K2's image for slot B"
check --node 1 --version 9.9.0 --running A --slot A=confirmed:9.9.0 --slot B=empty

step "3. the bootloader answers at node 5; 9.9.2 (counter 2) into B, confirms from B"
fc boot-stay
rc=$?
# accepted by the application at node 1; then feederctl waits for node 1,
# which is gone: the bootloader answers at the stored id 5 (exit 3, no
# answer, is the truth here)
grep -q "boot-stay: accepted" "$tmp/out" || rc=99
NODE=5 # the saved node id: the bootloader's too
fc info
rc2=$?
show
[ "$rc" -eq 3 ] && [ "$rc2" -eq 0 ] && grep -q "bootloader" "$tmp/out" &&
	pass "boot-stay: the bootloader answers at the stored node id 5" || fail "the bootloader at node 5: exit $rc/$rc2"
t0=$(date +%s)
fc flash $S2/feeder.update
rc=$?
show
[ "$rc" -eq 0 ] && grep -q "firmware 9.9.2 runs from slot B (image 9.9.2, confirmed)" "$tmp/out" &&
	pass "feederctl flash 9.9.2 through the bootloader: runs from B, confirmed ($(($(date +%s) - t0)) s)" ||
	fail "9.9.2: exit $rc"
check --node 5 --version 9.9.2 --running B --slot B=confirmed:9.9.2 --slot A=rejected:9.9.0 \
	--key-id "$K1" --security-counter 2 --param 0=5 --param 5=2000 --set-id 77 --set-crc "$SETCRC"

step "4. 9.9.2 at counter 1: refused for its counter, not for a read-only slot"
fc flash "$tmp/c1.update"
rc=$?
show
[ "$rc" -eq 1 ] && grep -q "security counter 1 below the node's 2" "$tmp/out" "$tmp/err" &&
	pass "feederctl flash: refused before a byte was sent (exit 1)" || fail "counter 1: exit $rc"
raw "$tmp/c1.bin" security-counter "the counter-1 image for slot A (the target, writable)"
check --node 5 --version 9.9.2 --running B --slot A=rejected:9.9.0

step "5. 9.9.4 (counter 2) into A"
t0=$(date +%s)
fc flash $S4/feeder.update
rc=$?
show
grep -q "erasing slot A (image 9.9.0, rejected)" "$tmp/out" "$tmp/err" &&
	pass "feederctl named the slot and the version it erases before the first erase" ||
	fail "no 'erasing slot A (image 9.9.0, rejected)' line"
[ "$rc" -eq 0 ] && grep -q "firmware 9.9.4 runs from slot A (image 9.9.4, confirmed)" "$tmp/out" &&
	pass "feederctl flash 9.9.4: runs from A, confirmed ($(($(date +%s) - t0)) s)" || fail "9.9.4: exit $rc"

step "6. the configuration and the set survived"
check --node 5 --version 9.9.4 --running A --slot A=confirmed:9.9.4 --slot B=confirmed:9.9.2 \
	--key-id "$K1" --security-counter 2 --param 0=5 --param 5=2000 --set-id 77 --set-crc "$SETCRC"
fc info --json
$PY -c 'import json,sys; j=json.load(open(sys.argv[1])); assert j["version"]=="9.9.4" and j["key_id"]==sys.argv[2] and j["security_counter"]==2, j' \
	"$tmp/out" "$K1" && pass "info --json: version 9.9.4, key_id $K1, security_counter 2" ||
	fail "info --json: $(cat "$tmp/out")"

if [ "$failures" -ne 0 ]; then
	echo "FAIL: test_qemu_update: $failures failure(s)"
	exit 1
fi
echo "PASS: test_qemu_update"
