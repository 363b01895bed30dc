#!/bin/bash
# test_feederctl_upload.sh - the block transfer end to end: feederctl upload
# over slcan-tcp into host-sim's scratch target (15, host-sim only), and the
# bytes checked on host-sim's side (--scratch-out, its CRC-32 line):
#   1. bad arguments: exit 2, one line on stderr, nothing sent;
#   2. a random 20000-byte file arrives byte for byte (progress on stderr,
#      time and throughput on stdout);
#   3. refusals with their reason, exit 1, the scratch content unchanged:
#      a target without a sink, a transfer while the drive runs;
#   4. a second file replaces the first; the end line gives its CRC;
#   transfer-status and transfer-abort print the feeder's TransferAck.
# Usage: tests/e2e/test_feederctl_upload.sh. Needs build/host/host-sim and
# build/host/feederctl. Prints PASS/FAIL lines; exits 0 if all pass.
. "$(dirname "$0")/../lib/lib.sh"
for b in "$HS" "$FC"; do
	[ -x "$b" ] || { echo "FAIL: $b not built (make $b)"; exit 1; }
done
tmp=$T
run() {
	local want=$1
	shift
	"$FC" "$@" >"$tmp/out" 2>"$tmp/err"
	local rc=$?
	if [ "$rc" -ne "$want" ]; then
		fail "feederctl $* exited $rc, want $want: $(cat "$tmp/out" "$tmp/err")"
		return 1
	fi
	return 0
}
crc() { $PY -c 'import sys, zlib; print("0x%08x" % zlib.crc32(open(sys.argv[1], "rb").read()))' "$1"; }

head -c 20000 /dev/urandom >"$tmp/a.bin"
head -c 777 /dev/urandom >"$tmp/b.bin"
: >"$tmp/empty.bin"
head -c 393211 /dev/zero >"$tmp/big.bin"

# ---- 1. bad arguments (nothing listens on NOHOST: a connect would exit 4) ----
free_port=$(tl_free_port)
NOHOST=slcan-tcp:127.0.0.1:$free_port
bad=0
while IFS= read -r args; do
	# shellcheck disable=SC2086
	"$FC" $args >"$tmp/out" 2>"$tmp/err"
	rc=$?
	if [ "$rc" -ne 2 ] || [ -s "$tmp/out" ] || [ "$(wc -l <"$tmp/err")" -ne 1 ]; then
		fail "bad arguments '$args': exit $rc, stdout '$(cat "$tmp/out")', stderr '$(cat "$tmp/err")'"
		bad=$((bad + 1))
	fi
done <<EOT
--can $NOHOST upload
--can $NOHOST upload $tmp/a.bin
--can $NOHOST upload $tmp/a.bin --target 0
--can $NOHOST upload $tmp/a.bin --target 16
--can $NOHOST upload $tmp/a.bin --target abc
--can $NOHOST upload $tmp/a.bin --target 15 --target 15
--can $NOHOST upload $tmp/none.bin --target 15
--can $NOHOST upload $tmp/empty.bin --target 15
--can $NOHOST upload $tmp/big.bin --target 15
--can $NOHOST upload $tmp/a.bin $tmp/b.bin --target 15
--can $NOHOST upload-coeffs
--can $NOHOST upload-coeffs $tmp/a.bin --target 15
--can $NOHOST status --target 15
--can $NOHOST transfer-status now
--can $NOHOST transfer-abort --target 15
--node 0 --can $NOHOST transfer-abort
--node 0 --can $NOHOST upload $tmp/a.bin --target 15
EOT
[ "$bad" -eq 0 ] && pass "bad upload arguments: exit 2, one line on stderr, nothing sent"

# ---- host-sim ----------------------------------------------------------------
tl_host_sim hs --seconds 120 --scratch-out "$tmp/scratch.bin" || exit 1
C=(--can "$CAN")

# ---- 2. a whole file -------------------------------------------------------------
if run 0 "${C[@]}" upload "$tmp/a.bin" --target 15; then
	if grep -q "^node 1: upload: 20000 bytes to node 1 target 15 in .* bytes/s), CRC-32 $(crc "$tmp/a.bin")" "$tmp/out" &&
		grep -q "^upload: 100 % (20000 of 20000 bytes)" "$tmp/err"; then
		pass "upload 20000 bytes: $(cat "$tmp/out")"
	else
		fail "upload output: $(cat "$tmp/out" "$tmp/err")"
	fi
fi

run 0 "${C[@]}" transfer-status && grep -q "^node 1: transfer complete, target 15, next segment 3334, error none" "$tmp/out" &&
	pass "transfer-status: $(cat "$tmp/out")"
run 0 "${C[@]}" transfer-abort && grep -q "^node 1: transfer complete, target 15" "$tmp/out" &&
	pass "transfer-abort with none receiving: $(cat "$tmp/out")"

# ---- 3. refusals -------------------------------------------------------------------
run 1 "${C[@]}" upload "$tmp/b.bin" --target 13 && grep -q "TransferControl refused: out-of-range" "$tmp/err" &&
	pass "a target without a sink: $(cat "$tmp/err")"
run 0 "${C[@]}" set --voltage 100 --freq 250 && run 0 "${C[@]}" start &&
	run 1 "${C[@]}" upload "$tmp/b.bin" --target 15 && grep -q "TransferControl refused: wrong-state" "$tmp/err" &&
	pass "upload while the drive runs: $(cat "$tmp/err")"
run 0 "${C[@]}" stop
tl_until 'run 0 "${C[@]}" status && grep -q "^node 1: idle," "$tmp/out"' hs || fail "not idle after stop: $(cat "$tmp/out")"

# ---- 4. a second file replaces the first ------------------------------------------
run 0 "${C[@]}" upload "$tmp/b.bin" --target 15 && pass "upload 777 bytes: $(cat "$tmp/out")"
tl_stop hs
if grep -q "^scratch target: 777 bytes, CRC-32 $(crc "$tmp/b.bin"), 2 commits, 0 aborts" "$tmp/hs.out" &&
	cmp -s "$tmp/b.bin" "$tmp/scratch.bin"; then
	pass "host-sim holds the last file byte for byte: $(grep '^scratch target' "$tmp/hs.out")"
else
	fail "host-sim's scratch content: $(cat "$tmp/hs.out")"
fi

tl_end
