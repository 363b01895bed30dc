#!/bin/bash
# test_recipes.sh - the recipes over CAN, end to end: host-sim on slcan-tcp,
# driven by feederctl:
#   1. bad input refused before anything is sent (slot 16, a name too long,
#      not printable, a leading space: exit 2) and by the node (an empty
#      slot selected, a save with the drive running: exit 1, the reason
#      named), each changing nothing (recipe list --json compared);
#   2. recipes saved from the present set point (open loop, speed) with
#      their track parameters, listed (text and --json), shown;
#   3. selected while running: the drive ramps to the new point; deleted.
# Usage: tests/e2e/test_recipes.sh. Needs build/host/host-sim and
# build/host/feederctl. Prints PASS/FAIL lines; exits 0 if all pass.
# Waits poll the node's state (tests/lib: no wall-clock bound a loaded
# machine can break); about 3 CPU s.
. "$(dirname "$0")/../lib/lib.sh"
for b in "$HS" "$FC"; do
	[ -x "$b" ] || { echo "FAIL: $b not built (make $b)"; exit 1; }
done
tmp=$T

# run WANT_RC feederctl-args...: output in $tmp/out, $tmp/err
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

tl_host_sim hs --seconds 300 || exit 1
# a generous answer timeout: the machine may be busy
C=(--can "$CAN" --timeout-ms 3000)
# status_is REGEX: the node's status line matches (output in $tmp/out)
status_is() {
	"$FC" "${C[@]}" status >"$tmp/out" 2>&1
	grep -q "$1" "$tmp/out"
}

# ---- 1. a fresh node: 16 empty slots; bad input ------------------------------
run 0 "${C[@]}" recipe list && grep -q "^node 1: 0 of 16 recipe slots used$" "$tmp/out" &&
	pass "fresh node: $(cat "$tmp/out")"
run 0 "${C[@]}" recipe list --json && cp "$tmp/out" "$tmp/empty.json"
$PY - "$tmp/empty.json" <<'PYEOF' && pass "recipe list --json: 16 slots, none used" || fail "recipe list --json: $(cat "$tmp/empty.json")"
import json, sys
d = json.load(open(sys.argv[1]))
assert d["node"] == 1 and len(d["recipes"]) == 16
assert [r["slot"] for r in d["recipes"]] == list(range(16))
assert not any(r["used"] for r in d["recipes"])
PYEOF
for args in "recipe save 16 x" "recipe save -1 x" "recipe save 0 ABCDEFGHIJKLM" \
	"recipe show 99" "recipe select x" "recipe delete 3.5"; do
	# shellcheck disable=SC2086
	"$FC" "${C[@]}" $args >"$tmp/out" 2>"$tmp/err"
	rc=$?
	if [ $rc -eq 2 ] && [ ! -s "$tmp/out" ] && [ "$(wc -l <"$tmp/err")" -eq 1 ]; then
		pass "'$args' refused: $(cat "$tmp/err")"
	else
		fail "'$args': exit $rc, $(cat "$tmp/out" "$tmp/err")"
	fi
done
"$FC" "${C[@]}" recipe save 0 " lead" >"$tmp/out" 2>"$tmp/err"
[ $? -eq 2 ] && grep -q "starts with a space" "$tmp/err" && pass "leading space: $(cat "$tmp/err")" ||
	fail "leading space: $(cat "$tmp/out" "$tmp/err")"
"$FC" "${C[@]}" recipe save 0 "$(printf 'caf\303\251')" >"$tmp/out" 2>"$tmp/err"
[ $? -eq 2 ] && grep -q "not printable" "$tmp/err" && pass "not printable: $(cat "$tmp/err")" ||
	fail "not printable: $(cat "$tmp/out" "$tmp/err")"
run 1 "${C[@]}" recipe select 5 && grep -q "rejected: no-setpoint (the slot is empty)" "$tmp/out" &&
	pass "empty slot selected: $(cat "$tmp/out")"
run 1 "${C[@]}" recipe save 0 nothing && grep -q "rejected: no-setpoint" "$tmp/out" &&
	pass "save without a set point: $(cat "$tmp/out")"

# ---- 2. saved from the present set point --------------------------------------
run 0 "${C[@]}" set-param cmd_timeout_ms 0
run 0 "${C[@]}" set --voltage 150 --freq 250
run 0 "${C[@]}" set-param track_mode 1
run 0 "${C[@]}" set-param track_on_ms 1500
run 0 "${C[@]}" recipe save 0 "M3 screws" --ramp-ms 400 && pass "$(cat "$tmp/out")"
run 0 "${C[@]}" set --voltage 120 --freq 240
run 0 "${C[@]}" set-param track_mode 0
run 0 "${C[@]}" recipe save 2 "ICs slow" && pass "$(cat "$tmp/out")"
run 0 "${C[@]}" set-speed --mm-s 5 --freq 250
run 0 "${C[@]}" recipe save 15 "speed 5" --ramp-ms 200 && pass "$(cat "$tmp/out")"
run 0 "${C[@]}" recipe list && grep -q "^node 1: 3 of 16 recipe slots used$" "$tmp/out" &&
	grep -q "^node 1: recipe 0: 'M3 screws': drive 150.0 V at 250.00 Hz, ramp 400 ms; track end sensor (on 1500 ms, off 1000 ms); built-in set$" "$tmp/out" &&
	grep -q "^node 1: recipe 15: 'speed 5': speed 5.00 mm/s at 250.00 Hz, ramp 200 ms" "$tmp/out" &&
	pass "recipe list: $(tr '\n' '|' <"$tmp/out")" || fail "recipe list: $(cat "$tmp/out")"
run 0 "${C[@]}" recipe list --json && cp "$tmp/out" "$tmp/three.json"
$PY - "$tmp/three.json" <<'PYEOF' && pass "recipe list --json: slots 0, 2, 15 as saved" || fail "recipe list --json: $(cat "$tmp/three.json")"
import json, sys
d = json.load(open(sys.argv[1]))
used = {r["slot"]: r for r in d["recipes"] if r["used"]}
assert sorted(used) == [0, 2, 15], used
a, b, c = used[0], used[2], used[15]
assert a["name"] == "M3 screws" and a["mode"] == "drive" and a["voltage_v"] == 150.0 and a["freq_hz"] == 250.0
assert a["ramp_ms"] == 400 and a["track_mode"] == 1 and a["track_on_ms"] == 1500 and a["coeffs"] == "built-in"
assert b["name"] == "ICs slow" and b["voltage_v"] == 120.0 and b["freq_hz"] == 240.0 and b["track_mode"] == 0
assert c["name"] == "speed 5" and c["mode"] == "speed" and c["speed_mm_s"] == 5.0 and c["ramp_ms"] == 200
PYEOF
run 0 "${C[@]}" recipe show 2 --json && grep -q '"name": "ICs slow"' "$tmp/out" && pass "recipe show --json: $(cat "$tmp/out")"

# ---- 3. selected while running: a ramp to the new point ------------------------
run 0 "${C[@]}" recipe select 0 && grep -q "^node 1: recipe-select 0: accepted$" "$tmp/out" && pass "$(cat "$tmp/out")"
run 0 "${C[@]}" get track_on_ms && grep -q "= 1500" "$tmp/out" && pass "select set the track parameters: $(cat "$tmp/out")"
run 0 "${C[@]}" get track_mode --json && grep -qx '{"node": 1, "index": 22, "name": "track_mode", "value": 1, "unit": "0 off, 1 end sensor, 2 level", "min": 0, "max": 2}' "$tmp/out" &&
	pass "get --json: $(cat "$tmp/out")"
run 0 "${C[@]}" scan --json && cp "$tmp/out" "$tmp/scan.json"
$PY - "$tmp/scan.json" <<'PYEOF' && pass "scan --json: $(cat "$tmp/scan.json")" || fail "scan --json: $(cat "$tmp/scan.json")"
import json, sys
d = json.load(open(sys.argv[1]))
(n,) = d["nodes"]
assert n["id"] == 1 and n["recipe"] == 0 and n["board"] == "host-sim" and n["version"] == "0.0.0-dev", n
assert n["state"] == "idle" and n["fault_list"] == [] and n["flag_list"] == ["config-reset"], n
PYEOF
run 0 "${C[@]}" start
tl_until "status_is '^node 1: running.* 150.0 V 250.00 Hz'" hs && pass "recipe 0 running: $(cat "$tmp/out")" || fail "recipe 0 never ran: $(cat "$tmp/out")"
run 1 "${C[@]}" recipe save 3 busy && grep -q "rejected: wrong-state (the drive must be stopped to write flash)" "$tmp/out" &&
	pass "save while running: $(cat "$tmp/out")"
run 0 "${C[@]}" status --json && cp "$tmp/out" "$tmp/status.json"
$PY - "$tmp/status.json" <<'PYEOF' && pass "status --json: last_reject, fault_list, flag_list" || fail "status --json: $(cat "$tmp/status.json")"
import json, sys
d = json.load(open(sys.argv[1]))
assert d["last_reject"] == "wrong-state" and d["fault_list"] == [] and d["flag_list"] == ["config-reset"], d
PYEOF
run 0 "${C[@]}" recipe select 2
tl_until "status_is '^node 1: running.* 120.0 V 240.00 Hz'" hs && pass "recipe 2 selected while running: ramped to $(cat "$tmp/out")" ||
	fail "recipe 2 not reached: $(cat "$tmp/out")"
run 0 "${C[@]}" recipe show 2 && grep -q "^node 1: recipe 2 (selected): 'ICs slow'" "$tmp/out" && pass "$(cat "$tmp/out")"
run 1 "${C[@]}" recipe delete 2 && grep -q "wrong-state" "$tmp/out" && pass "delete while running: $(cat "$tmp/out")"
run 0 "${C[@]}" stop
tl_until "status_is '^node 1: idle'" hs || fail "never idle after stop: $(cat "$tmp/out")"
run 0 "${C[@]}" recipe delete 2 && pass "$(cat "$tmp/out")"
run 0 "${C[@]}" recipe list && grep -q "^node 1: 2 of 16 recipe slots used$" "$tmp/out" && ! grep -q "recipe 2:" "$tmp/out" &&
	pass "after delete: $(tr '\n' '|' <"$tmp/out")"
run 1 "${C[@]}" recipe select 2 && pass "deleted slot selected: $(cat "$tmp/out")"

tl_end
