#!/bin/bash
# test_backup_restore.sh - feederctl backup and restore over CAN, two
# host-sim nodes on slcan-tcp: node A configured (parameters, three
# recipes, a stored and active coefficient set of its own), backed up; node B
# fresh from the factory (defaults, no recipes, no stored set) restored from
# the file: B's backup then equals A's but for nothing (the same
# parameters, recipes, blob bytes, active flag), and B runs the set.
# Refused, with a clear message and nothing changed (B's backup compared
# before and after): a damaged file (a flipped base64 character: the blob's
# CRC), a truncated file, a file from another board, from an incompatible
# firmware, with an unknown parameter, a recipe slot out of range, a name
# too long; a restore while the drive runs.
# Usage: tests/e2e/test_backup_restore.sh. Needs build/host/host-sim,
# build/host/feederctl and build/host/feeder-model.
# Waits poll the node's state (tests/lib: no wall-clock bound a loaded
# machine can break); about 4 CPU s.
. "$(dirname "$0")/../lib/lib.sh"
for b in "$HS" "$FC" "$FM"; do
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
tl_host_sim a --seconds 300 || exit 1
A=(--can "$CAN" --timeout-ms 3000)
tl_host_sim b --seconds 300 || exit 1
B=(--can "$CAN" --timeout-ms 3000)
# status_is REGEX: node B's status line matches (output in $tmp/out)
status_is() {
	"$FC" "${B[@]}" status >"$tmp/out" 2>&1
	grep -q "$1" "$tmp/out"
}

# ---- node A: configured -------------------------------------------------------
# a coefficient set of its own (a feeder 5 % stiffer: not the built-in set)
"$FM" codegen --params tests/params/plant-stiffer-5pct.ini --tick-hz 40000 --blob "$tmp/set.bin" >/dev/null ||
	{ echo "FAIL: feeder-model codegen"; exit 1; }
run 0 "${A[@]}" upload-coeffs "$tmp/set.bin" && run 0 "${A[@]}" use-stored-coeffs && pass "A: $(head -1 "$tmp/out")"
run 0 "${A[@]}" set-param vmax_dV 2000
run 0 "${A[@]}" set-param slew_V_per_s 750
run 0 "${A[@]}" set-param track_mode 2
run 0 "${A[@]}" set-param heartbeat_ms 250
run 0 "${A[@]}" set --voltage 150 --freq 250
run 0 "${A[@]}" recipe save 0 "M3 screws" --ramp-ms 300
run 0 "${A[@]}" set --voltage 110 --freq 230
run 0 "${A[@]}" recipe save 7 "0402 caps"
run 0 "${A[@]}" set-speed --mm-s 4.5 --freq 240
run 0 "${A[@]}" recipe save 15 "speed 4.5"
run 0 "${A[@]}" save
run 0 "${A[@]}" backup "$tmp/a.json" && pass "backup A: $(cat "$tmp/out")"
[ ! -e "$tmp/a.json.part" ] || fail "backup left its .part file"
$PY - "$tmp/a.json" "$tmp/set.bin" <<'PYEOF' && pass "A's backup holds its parameters, 3 recipes and its set's bytes" || fail "A's backup: $(head -c 600 "$tmp/a.json")"
import base64, json, sys
d = json.load(open(sys.argv[1]))
assert d["format"] == "feeder-backup" and d["format_version"] == 1 and d["board"] == "host-sim", d
assert d["params"]["vmax_dV"] == 2000 and d["params"]["track_mode"] == 2 and d["params"]["heartbeat_ms"] == 250
assert [r["slot"] for r in d["recipes"]] == [0, 7, 15]
assert d["recipes"][0]["name"] == "M3 screws" and d["recipes"][0]["value"] == 1500 and d["recipes"][0]["ramp_ms"] == 300
assert d["recipes"][2]["mode"] == "speed" and d["recipes"][2]["value"] == 450
assert d["coeffs"]["active"] is True
assert base64.b64decode(d["coeffs"]["blob_base64"]) == open(sys.argv[2], "rb").read()
PYEOF

# ---- node B: fresh; bad files refused, nothing changed -------------------------
run 0 "${B[@]}" backup "$tmp/b0.json"
same_as_b0() { # what: B unchanged since b0.json
	"$FC" "${B[@]}" backup "$tmp/bnow.json" >/dev/null 2>&1 && cmp -s "$tmp/b0.json" "$tmp/bnow.json" ||
		fail "$1: node B changed"
}
$PY - "$tmp" <<'PYEOF'
import json, sys, os
t = sys.argv[1]
text = open(os.path.join(t, "a.json")).read()
d = json.loads(text)
def put(name, obj):
    open(os.path.join(t, name), "w").write(json.dumps(obj) if not isinstance(obj, str) else obj)
b = d["coeffs"]["blob_base64"]
k = len(b) // 2
bad = dict(d, coeffs=dict(d["coeffs"], blob_base64=b[:k] + ("A" if b[k] != "A" else "B") + b[k + 1:]))
put("damaged.json", bad)
put("truncated.json", text[: len(text) * 2 // 3])
put("board.json", dict(d, board="stm32f405-feeder"))
put("firmware.json", dict(d, firmware="7.1.0"))
put("unknown.json", dict(d, params=dict(d["params"], flux_capacitor=1)))
put("range.json", dict(d, params=dict(d["params"], vmax_dV=99999)))
put("slot.json", dict(d, recipes=d["recipes"] + [dict(d["recipes"][0], slot=16)]))
put("name.json", dict(d, recipes=[dict(d["recipes"][0], name="a name far too long")]))
put("notjson.json", "this is not json")
PYEOF
for f in damaged truncated unknown range slot name notjson; do
	"$FC" "${B[@]}" restore "$tmp/$f.json" >"$tmp/out" 2>"$tmp/err"
	rc=$?
	if [ $rc -eq 2 ] && [ ! -s "$tmp/out" ] && grep -q "nothing sent" "$tmp/err"; then
		pass "$f file refused before anything is sent: $(cat "$tmp/err")"
	else
		fail "$f file: exit $rc: $(cat "$tmp/out" "$tmp/err")"
	fi
done
for f in board firmware; do
	run 1 "${B[@]}" restore "$tmp/$f.json" && grep -q "refused: .*nothing changed" "$tmp/out" &&
		pass "$f mismatch refused: $(cat "$tmp/out")"
done
same_as_b0 "the refused files"
run 0 "${B[@]}" set-param cmd_timeout_ms 0
run 0 "${B[@]}" set --voltage 100 --freq 250
run 0 "${B[@]}" start
tl_until "status_is '^node 1: running'" b || fail "B never ran: $(cat "$tmp/out")"
run 1 "${B[@]}" restore "$tmp/a.json" && grep -q "refused: the drive is" "$tmp/out" &&
	pass "restore while running: $(cat "$tmp/out")"
run 0 "${B[@]}" stop
tl_until "status_is '^node 1: idle'" b || fail "B never idle after stop: $(cat "$tmp/out")"
run 0 "${B[@]}" set-param cmd_timeout_ms 1000

# ---- restore A's backup onto B: B is A ----------------------------------------
run 0 "${B[@]}" restore "$tmp/a.json" && pass "restore onto B: $(cat "$tmp/out")"
run 0 "${B[@]}" backup "$tmp/b1.json"
$PY - "$tmp/a.json" "$tmp/b1.json" <<'PYEOF' && pass "B's backup after the restore = A's (parameters, recipes, the set's bytes, active)" || fail "B after restore differs: $(diff <(tr ',' '\n' <"$tmp/a.json") <(tr ',' '\n' <"$tmp/b1.json") | head -20)"
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
assert a == b, [k for k in a if a[k] != b.get(k)]
PYEOF
run 0 "${B[@]}" info && grep -q "stored" "$tmp/out" && pass "B runs the stored set: $(grep -i set "$tmp/out" | head -1)"
run 0 "${B[@]}" recipe list && grep -q "3 of 16" "$tmp/out" && pass "B's recipes: $(tr '\n' '|' <"$tmp/out")"

tl_end
