#!/bin/bash
# test_flash.sh - the firmware update end to end on host-sim: feederctl
# flash over slcan-tcp into host-sim's two RAM image slots (host-sim models
# the boot after BootCommand Reset: the boot decision of firmware/boot/common/image.c
# on its slots; the firmware that runs is always this build, the slot states
# are real). Update files made by tests/e2e/mkupdate.py (board 3, host-sim's
# slot addresses, a random body):
#   1. bad arguments and bad files: exit 2, nothing sent (a corrupted file:
#      its CRC; a damaged image: its header CRC; an image without a valid
#      signature, a CRC-only one);
#   2. info: both slots empty, A the target; info --json's keys;
#   3. flash 1.2.4: into A, progress bar on stderr, time and throughput, the
#      reset, A runs confirmed;
#   4. refusals before anything is written, exit 1, the slots unchanged: a
#      file for another board, a file without an image for the target slot,
#      the drive running (wrong-state); the node's own refusals of a lying
#      image sent raw (upload --target 2): another board, a state word set,
#      the wrong slot (bad-data, the target slot not erased), an image signed
#      by another key (signature, not erased), a CRC-only image (signature at
#      the commit: the slot invalid, never pending);
#   5. flash 1.2.5 into B, B runs; an interrupted flash (SIGINT mid-way:
#      Abort) leaves the target invalid and the running slot untouched, and
#      the next flash succeeds;
#   6. rollback: A runs again, B rejected; rollback again: no-image;
#   7. flash --no-reset: the target pending, nothing reset.
#   8. feederctl's own checks against the node's DeviceInfo (key, security
#      counter), before a byte is sent: a file signed by another key ("signed
#      by another key (file K1, node K2)"); 1.3.1 with counter 1 confirmed
#      (the node's minimum 1: info and info --json say so); a file with
#      counter 0 ("security counter 0 below the node's 1").
# Usage: tests/e2e/test_flash.sh. Needs build/host/host-sim and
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
MK() { $PY tests/e2e/mkupdate.py "$@" --addr-a 0x10000000 --addr-b 0x10020000; }
MK "$tmp/v124.update" --board 3 --version 1.2.4 --seed 1
MK "$tmp/v125.update" --board 3 --version 1.2.5 --seed 2
MK "$tmp/v126.update" --board 3 --version 1.2.6 --seed 3 --body 90000
MK "$tmp/f405.update" --board 1 --version 9.9.9 --seed 4
MK "$tmp/corrupt.update" --board 3 --version 1.2.7 --seed 5 --corrupt-crc
MK "$tmp/badhdr.update" --board 3 --version 1.2.7 --seed 5 --bad-header-crc
MK "$tmp/only-a.update" --board 3 --version 1.2.8 --seed 6 --only-slot 0
MK "$tmp/raw-board1-b.img" --board 1 --version 6.6.6 --seed 7 --only-slot 1 --raw
MK "$tmp/raw-commit-b.img" --board 3 --version 6.6.6 --seed 7 --only-slot 1 --raw --commit-word
MK "$tmp/raw-slot-a.img" --board 3 --version 6.6.6 --seed 7 --only-slot 0 --raw
MK "$tmp/unsigned.update" --board 3 --version 1.2.9 --seed 8 --unsigned
MK "$tmp/raw-unsigned-b.img" --board 3 --version 6.6.7 --seed 9 --only-slot 1 --raw --unsigned
(umask 077 && openssl genpkey -algorithm ed25519 -out "$tmp/other.pem") || exit 1
MK "$tmp/raw-other-key-b.img" --board 3 --version 6.6.8 --seed 9 --only-slot 1 --raw --key "$tmp/other.pem"
MK "$tmp/other-key.update" --board 3 --version 1.3.0 --seed 10 --key "$tmp/other.pem"
MK "$tmp/ctr1.update" --board 3 --version 1.3.1 --seed 11 --counter 1
MK "$tmp/ctr0.update" --board 3 --version 1.3.2 --seed 12
OTHER_ID=$(build/host/mkimage key-id --key "$tmp/other.pem")
NODE_ID=$(build/host/mkimage key-id --key build/keys/dev-ed25519.pem)
head -c 5000 /dev/urandom >"$tmp/junk.update"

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
--can $NOHOST flash
--can $NOHOST flash $tmp/none.update
--can $NOHOST flash $tmp/junk.update
--can $NOHOST flash $tmp/corrupt.update
--can $NOHOST flash $tmp/badhdr.update
--can $NOHOST flash $tmp/v124.update $tmp/v125.update
--can $NOHOST flash $tmp/v124.update --no-reset --no-reset
--can $NOHOST status --no-reset
--can $NOHOST rollback now
--node 0 --can $NOHOST flash $tmp/v124.update
--node 0 --can $NOHOST rollback
EOT
[ "$bad" -eq 0 ] && pass "bad flash arguments and files: exit 2, one line on stderr, nothing sent"
grep -q "corrupted (its CRC-32 does not match)" <("$FC" --can "$NOHOST" flash "$tmp/corrupt.update" 2>&1) &&
	pass "a corrupted file: refused by its CRC before the port opens"
grep -q "is not validly signed" <("$FC" --can "$NOHOST" flash "$tmp/unsigned.update" 2>&1) &&
	pass "a CRC-only file (every CRC right, no signature): refused before the port opens"

# ---- host-sim ----------------------------------------------------------------
tl_host_sim hs --seconds 300 || exit 1
C=(--can "$CAN")
slots() { "$FC" "${C[@]}" info | grep ": slot "; }

# ---- 2. info ------------------------------------------------------------------
run 0 "${C[@]}" info && grep -q "^node 1: slot A: empty, update target$" "$tmp/out" &&
	grep -q "^node 1: slot B: empty$" "$tmp/out" && pass "info: both slots empty, A the update target"
if run 0 "${C[@]}" info --json; then
	$PY - "$tmp/out" <<'PYEOF' && pass "info --json: version, board, tick_hz, active_slot, slots (version, crc, state)" || fail "info --json: $(cat "$tmp/out")"
import json, sys
j = json.load(open(sys.argv[1]))
assert set(("version", "board", "tick_hz", "active_slot", "slots")) <= set(j), j
assert j["board"] == "host-sim" and j["tick_hz"] == 40000 and j["active_slot"] is None, j
assert [s["state"] for s in j["slots"]] == ["empty", "empty"], j
assert all(set(("version", "crc", "state")) <= set(s) for s in j["slots"]), j
PYEOF
fi

# ---- 3. a first image ---------------------------------------------------------
if run 0 "${C[@]}" flash "$tmp/v124.update"; then
	if grep -q "^node 1: flash: 32768 bytes into slot A in .* s (.* bytes/s)" "$tmp/out" &&
		grep -q "^node 1: reset: firmware .* runs from slot A (image 1.2.4, confirmed)$" "$tmp/out" &&
		grep -q "^node 1: flash: slot A confirmed$" "$tmp/out" &&
		grep -q "^flash: \[#*\] 100 %" "$tmp/err"; then
		pass "flash 1.2.4: $(head -1 "$tmp/out")"
	else
		fail "flash 1.2.4 output: $(cat "$tmp/out" "$tmp/err")"
	fi
fi
before=$(slots)
echo "$before" | grep -q "slot A: confirmed, version 1.2.4, .*running" && echo "$before" | grep -q "slot B: empty, update target" &&
	pass "after the update: A confirmed and running, B the target"

# ---- 4. refusals: nothing written -------------------------------------------------
run 1 "${C[@]}" flash "$tmp/f405.update" && grep -q "rejected: .* is for board stm32f405-feeder (1), the node is host-sim (3)" "$tmp/out" &&
	[ "$(slots)" = "$before" ] && pass "a file for another board: refused, nothing written"
run 1 "${C[@]}" flash "$tmp/only-a.update" && grep -q "has no image linked for slot B, the update target" "$tmp/out" &&
	[ "$(slots)" = "$before" ] && pass "a file without an image for the target slot: refused"
run 0 "${C[@]}" set --voltage 100 --freq 250 && run 0 "${C[@]}" start &&
	run 1 "${C[@]}" flash "$tmp/v125.update" && grep -q "TransferControl refused: wrong-state" "$tmp/out" &&
	run 1 "${C[@]}" rollback && grep -q "rollback: rejected: wrong-state" "$tmp/out" &&
	pass "flash and rollback while the drive runs: wrong-state"
run 0 "${C[@]}" stop
tl_until 'run 0 "${C[@]}" status && grep -q "^node 1: idle," "$tmp/out"' hs || fail "not idle after stop: $(cat "$tmp/out")"
[ "$(slots)" = "$before" ] && pass "the slots unchanged by the refusals with the drive running"
# a header for another board or slot: refused at the first block, before the erase
for raw in raw-board1-b raw-slot-a; do
	if run 1 "${C[@]}" upload "$tmp/$raw.img" --target 2 && grep -q "ended the transfer: write, bad-data" "$tmp/err" &&
		[ "$(slots)" = "$before" ]; then
		pass "the node refuses a lying header ($raw) before anything is written: $(tail -1 "$tmp/err")"
	else
		fail "$raw: $(cat "$tmp/out" "$tmp/err"); slots $(slots)"
	fi
done
# signed by another key: its key id is not the node's, refused at the first
# block (nothing erased); a CRC-only image (the review's forgery): written,
# its signature refused at the commit, the slot invalid, never pending
if run 1 "${C[@]}" upload "$tmp/raw-other-key-b.img" --target 2 && grep -q "ended the transfer: write, signature" "$tmp/err" &&
	[ "$(slots)" = "$before" ]; then
	pass "the node refuses an image signed by another key before anything is written: $(tail -1 "$tmp/err")"
else
	fail "raw-other-key-b: $(cat "$tmp/out" "$tmp/err"); slots $(slots)"
fi
if run 1 "${C[@]}" upload "$tmp/raw-unsigned-b.img" --target 2 && grep -q "ended the transfer: commit, signature" "$tmp/err" &&
	slots | grep -q "slot B: invalid" && slots | grep -q "slot A: confirmed, version 1.2.4, .*running"; then
	pass "the node refuses a CRC-only image at the commit: B invalid, A untouched"
else
	fail "raw-unsigned-b: $(cat "$tmp/out" "$tmp/err"); slots $(slots)"
fi
# a state word set in the file (a commit it never earned): the header is
# right, so the slot was erased; the block holding the word is refused and
# the slot stays invalid (never pending); the running slot untouched
if run 1 "${C[@]}" upload "$tmp/raw-commit-b.img" --target 2 && grep -q "ended the transfer: write, bad-data" "$tmp/err" &&
	slots | grep -q "slot B: invalid" && slots | grep -q "slot A: confirmed, version 1.2.4, .*running"; then
	pass "the node refuses an image carrying a commit word: B invalid, A untouched"
else
	fail "raw-commit-b: $(cat "$tmp/out" "$tmp/err"); slots $(slots)"
fi

# ---- 5. a second image, an interrupted one --------------------------------------
run 0 "${C[@]}" flash "$tmp/v125.update" && grep -q "runs from slot B (image 1.2.5, confirmed)" "$tmp/out" &&
	pass "flash 1.2.5 into B: $(grep 'reset: firmware' "$tmp/out")"
"$FC" "${C[@]}" flash "$tmp/v126.update" >"$tmp/int.out" 2>"$tmp/int.err" &
fpid=$!
# (SIGINT once it is a third of the way: on a slow machine it gets there later, not never)
tl_until 'grep -qE "\] +3[0-9] %" "$tmp/int.err" || ! kill -0 $fpid 2>/dev/null'
kill -INT "$fpid"
wait "$fpid"
rc=$?
s=$(slots)
if [ "$rc" -eq 3 ] && grep -q "flash interrupted (Abort sent, acknowledged)" "$tmp/int.err" &&
	echo "$s" | grep -q "slot A: invalid" && echo "$s" | grep -q "slot B: confirmed, version 1.2.5, .*running"; then
	pass "an interrupted flash: Abort, slot A invalid, B untouched and running"
else
	fail "interrupted flash: rc $rc $(cat "$tmp/int.out" "$tmp/int.err"); $s"
fi
if run 0 "${C[@]}" transfer-status && grep -q "transfer idle, target 2, .* error aborted" "$tmp/out"; then
	pass "transfer-status after the interruption: $(cat "$tmp/out")"
else
	fail "transfer-status after the interruption: $(cat "$tmp/out" "$tmp/err")"
fi
run 0 "${C[@]}" flash "$tmp/v126.update" && grep -q "runs from slot A (image 1.2.6, confirmed)" "$tmp/out" &&
	pass "flash after the interruption: $(head -1 "$tmp/out")"

# ---- 6. rollback ----------------------------------------------------------------
run 0 "${C[@]}" rollback && grep -q "rollback: firmware .* runs from slot B (image 1.2.5, confirmed)" "$tmp/out" &&
	slots | grep -q "slot A: rejected, version 1.2.6" && pass "rollback: B (1.2.5) runs again, A rejected"
run 1 "${C[@]}" rollback && grep -q "rollback: rejected: no-image" "$tmp/out" &&
	pass "rollback without a confirmed other image: no-image, exit 1"

# ---- 7. --no-reset ----------------------------------------------------------------
run 0 "${C[@]}" flash "$tmp/v124.update" --no-reset && grep -q "slot A pending; it starts on trial at the next reset" "$tmp/out" &&
	slots | grep -q "slot A: pending, version 1.2.4" && slots | grep -q "slot B: confirmed, version 1.2.5, .*running" &&
	pass "flash --no-reset: A pending, B still runs"

# ---- 8. the node's key and security counter, checked before a byte is sent ----
before=$(slots)
run 1 "${C[@]}" flash "$tmp/other-key.update" &&
	grep -q "signed by another key (file $OTHER_ID, node $NODE_ID)" "$tmp/out" && ! grep -q "erasing" "$tmp/out" &&
	[ "$(slots)" = "$before" ] && pass "a file signed by another key: refused before a byte is sent: $(cat "$tmp/out")" ||
	fail "other key: $(cat "$tmp/out" "$tmp/err")"
run 0 "${C[@]}" flash "$tmp/ctr1.update" && grep -q "runs from slot A (image 1.3.1, confirmed)" "$tmp/out" &&
	pass "1.3.1 (security counter 1) into A: confirmed"
run 0 "${C[@]}" info && grep -q "key id $NODE_ID, security counter 1" "$tmp/out" &&
	pass "info: $(grep 'key id' "$tmp/out")" || fail "info: $(cat "$tmp/out")"
run 0 "${C[@]}" info --json &&
	$PY -c 'import json,sys; j=json.load(open(sys.argv[1])); assert j["key_id"]==sys.argv[2] and j["security_counter"]==1, j' \
		"$tmp/out" "$NODE_ID" && pass "info --json: key_id $NODE_ID, security_counter 1" || fail "info --json: $(cat "$tmp/out")"
before=$(slots)
run 1 "${C[@]}" flash "$tmp/ctr0.update" && grep -q "security counter 0 below the node's 1" "$tmp/out" &&
	[ "$(slots)" = "$before" ] && pass "a file below the node's counter: refused before a byte is sent: $(cat "$tmp/out")" ||
	fail "counter 0: $(cat "$tmp/out" "$tmp/err")"

tl_end
