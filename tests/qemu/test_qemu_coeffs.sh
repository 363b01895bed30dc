#!/bin/bash
# test_qemu_coeffs.sh - coefficient sets on the QEMU board, with
# feederctl over the board's SLCAN adapter (USART1 on a TCP port):
#   1. info: tick 40000 Hz, board qemu-netduinoplus2 (cut to 14), the
#      built-in set running with the id codegen gives the build's parameters
#      (feeder-model codegen --blob --json: set_crc), nothing stored; the
#      serial (DeviceInfo pages 15, 16) the board's hal_board_uid gives
#      without a launcher's instance: "QEMU", eight zero bytes;
#   2. use-stored-coeffs with nothing stored: rejected, bad-data;
#   3. upload-coeffs of a set for a heavier platform (283.86 Hz), then
#      use-stored-coeffs, info: the stored set runs with its id and
#      resonance; after a system reset (QEMU's monitor) it still runs (the
#      RAM slots survive a reset, as flash would); use-builtin-coeffs.
#      Step 3 needs the block transfer: while feederctl reports that it has none, step 3 is
#      reported as SKIP, and steps 1-2 still decide the result.
# Usage: tests/qemu/test_qemu_coeffs.sh. Needs build/qemu-netduinoplus2/
# boot.elf and feeder-factory.bin, build/host/feederctl, build/host/feeder-model, qemu-system-arm.
. "$(dirname "$0")/../lib/lib.sh"
for b in "$QEMU_BOOT" "$QEMU_FACTORY" "$FC" "$FM"; do
	[ -e "$b" ] || { echo "FAIL: $b not built (make $b)"; exit 1; }
done
tmp=$T
# The sets first (feeder-model, python): the board's QEMU (-icount
# sleep=off) burns a core for every wall second it runs, so it starts after
# them. The built-in set's id, and the heavier platform's set (step 3).
"$FM" codegen --params model/params/chao2007.ini --tick-hz 40000 --blob "$tmp/builtin.bin" --json >"$tmp/cg.json" ||
	fail "feeder-model codegen --blob"
want_id=$($PY -c 'import json, sys; print("0x%08X" % json.load(open(sys.argv[1]))["set_crc"])' "$tmp/cg.json")
cp model/params/chao2007.ini "$tmp/heavy.ini"
$PY - "$tmp/heavy.ini" <<'PYEOF'
import re, sys
p = sys.argv[1]
s = open(p).read()
m = re.search(r"^(\s*platform_g\s*=\s*)([0-9.eE+-]+)", s, re.M)
if not m:
    sys.exit("no platform_g in the parameter file")
s = s[:m.start(2)] + repr(float(m.group(2)) * 1.4) + s[m.end(2):]
open(p, "w").write(s)
PYEOF
"$FM" codegen --params "$tmp/heavy.ini" --tick-hz 40000 --blob "$tmp/heavy.bin" --set-id 0x00C0FFEE >/dev/null ||
	fail "feeder-model codegen --blob (heavy)"
tl_qemu board || exit 1
C=(--can "$CAN" --timeout-ms 5000)
# fc ARGS: feederctl, output in $tmp/out and $tmp/err; its exit status
fc() { "$FC" "${C[@]}" "$@" >"$tmp/out" 2>"$tmp/err"; }
info() { fc info "$@"; }
# until the application answers info: the board booting (QEMU just
# started, or after a reset: the bootloader's window first, which answers
# only part of DeviceInfo, then the jump). A wait for a state, with
# tests/lib's budget; feederctl's own set-up waits for the adapter's V.
app_info() { tl_until 'info && grep -q ": firmware " "$tmp/out"' board; }

# ---- 1. info ----
if app_info; then
	grep -q "^node 1: firmware 0.0.0-dev on qemu-netduinop, tick 40000 Hz$" "$tmp/out" &&
		grep -q "^node 1: coefficient set: built-in, id $want_id, CRC $want_id, resonance 330.00 Hz; stored set: none$" "$tmp/out" &&
		grep -q "^node 1: serial 51454d550000000000000000$" "$tmp/out" &&
		pass "info: $(tr '\n' ' ' <"$tmp/out")" || fail "info: $(cat "$tmp/out")"
else
	fail "info: no answer: $(cat "$tmp/out" "$tmp/err")"
fi

# ---- 2. nothing stored ----
fc use-stored-coeffs
rc=$?
[ "$rc" -eq 1 ] && grep -q "rejected: bad-data" "$tmp/out" && pass "use-stored-coeffs, nothing stored: $(cat "$tmp/out")" ||
	fail "use-stored-coeffs, nothing stored: exit $rc: $(cat "$tmp/out")"

# ---- 3. upload, activate, reset ----
fc upload-coeffs "$tmp/heavy.bin"
rc=$?
if [ "$rc" -eq 4 ] && grep -q "no block transfer" "$tmp/err"; then
	echo "SKIP: upload-coeffs: $(cat "$tmp/err")"
elif [ "$rc" -ne 0 ]; then
	fail "upload-coeffs: exit $rc: $(cat "$tmp/out" "$tmp/err")"
else
	pass "upload-coeffs: $(cat "$tmp/out")"
	fc use-stored-coeffs && pass "use-stored-coeffs: $(cat "$tmp/out")" ||
		fail "use-stored-coeffs: $(cat "$tmp/out")"
	info && grep -q "coefficient set: stored, id 0x00C0FFEE, CRC 0x[0-9A-F]*, resonance 283.86 Hz; stored set: active" "$tmp/out" &&
		pass "info after activation: $(tr '\n' ' ' <"$tmp/out")" || fail "info after activation: $(cat "$tmp/out")"
	tl_monitor board system_reset >/dev/null
	app_info && grep -q "coefficient set: stored, id 0x00C0FFEE" "$tmp/out" &&
		pass "after a system reset: $(tr '\n' ' ' <"$tmp/out")" || fail "after a system reset: $(cat "$tmp/out")"
	fc use-builtin-coeffs && pass "use-builtin-coeffs: $(cat "$tmp/out")" ||
		fail "use-builtin-coeffs: $(cat "$tmp/out")"
fi

tl_end
