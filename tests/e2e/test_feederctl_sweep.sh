#!/bin/bash
# test_feederctl_sweep.sh - `feederctl sweep` end to end over host-sim's
# slcan-tcp, on the 280 Hz test plant with the stock image:
#   1. bad sweep arguments: exit 2, one line on stderr, nothing sent;
#   2. a narrow sweep (260..300 Hz, 4 Hz, 100 ms: 11 points, about 1.5 s real
#      time) with --csv: exactly the header freq_hz,gain_m_s2_per_V,phase_deg,
#      voltage_V and one row per point on stdout, the result on stderr, the
#      resonance within 0.5 % of the plant's 280 Hz, exit 0, the drive idle;
#   3. refusals with their reason, exit 1: a voltage above sweep_vmax_dV,
#      the sensor off (no-sensor);
#   4. under a sensor fault (10 counts of noise): fault-active naming the
#      sensor fault, exit 1 (a second host-sim, about 1 s).
# Usage: tests/e2e/test_feederctl_sweep.sh. Prints PASS/FAIL lines; exits 0
# if all pass.
. "$(dirname "$0")/../lib/lib.sh"
for b in "$HS" "$FC"; do
	[ -x "$b" ] || { echo "FAIL: $b not built (make $b)"; exit 1; }
done
tmp=$T
PLANT=tests/params/plants/plant-280hz-heavy-weak.ini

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

# ---- 1. bad arguments (nothing listens on the port: a send would exit 4) ----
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
done <<EOA
--can $NOHOST sweep --from 300 --to 260
--can $NOHOST sweep --from 0
--can $NOHOST sweep --to 700
--can $NOHOST sweep --step abc
--can $NOHOST sweep --dwell-ms 5
--can $NOHOST sweep --dwell-ms 2000
--can $NOHOST sweep --voltage 20.3
--can $NOHOST sweep --voltage 200
--can $NOHOST sweep --freq 300
--can $NOHOST --node 0 sweep
--can $NOHOST status --from 300
--can $NOHOST sweep extra
EOA
[ "$bad" -eq 0 ] && pass "sweep: bad arguments: exit 2, one line on stderr, nothing sent"

# ---- host-sim on the 280 Hz plant --------------------------------------------
tl_host_sim hs --seconds 120 --plant-params "$PLANT" || exit 1
C=(--can "$CAN" --timeout-ms 3000)

# ---- 2. a narrow sweep, CSV -----------------------------------------------------
if run 0 "${C[@]}" sweep --from 260 --to 300 --step 4 --dwell-ms 100 --voltage 20 --csv; then
	if $PY - "$tmp/out" "$tmp/err" <<'PY'; then
import sys
rows = open(sys.argv[1]).read().splitlines()
err = open(sys.argv[2]).read()
assert rows[0] == "freq_hz,gain_m_s2_per_V,phase_deg,voltage_V", rows[0]
pts = [tuple(float(x) for x in r.split(",")) for r in rows[1:]]
assert len(pts) == 11, len(pts)
assert [p[0] for p in pts] == [260.0 + 4 * i for i in range(11)], pts
assert all(p[3] == 20.0 for p in pts) and all(p[1] > 0 for p in pts)
# the acceleration's phase falls through +90 deg across the resonance
assert pts[0][2] > 90 > pts[-1][2], pts
import re
m = re.search(r"sweep done: resonance ([0-9.]+) Hz", err)
assert m, err
res = float(m.group(1))
assert abs(res - 280.0) / 280.0 <= 0.005, res
print("  %d points, resonance %.2f Hz (plant 280.00 Hz, %+.3f %%)" % (len(pts), res, 100 * (res - 280) / 280))
PY
		pass "sweep --csv: header, 11 rows, resonance within 0.5 % ($(cat "$tmp/err"))"
	else
		fail "sweep --csv output: $(cat "$tmp/out" "$tmp/err")"
	fi
fi
run 0 "${C[@]}" status && grep -q "^node 1: idle," "$tmp/out" && pass "idle after the sweep: $(cat "$tmp/out")"

# ---- 3. refusals ---------------------------------------------------------------
run 1 "${C[@]}" sweep --voltage 41 && grep -q "^node 1: sweep: rejected: out-of-range$" "$tmp/out" &&
	pass "sweep --voltage 41 (above sweep_vmax_dV 40 V): rejected out-of-range, exit 1"
run 0 "${C[@]}" set-param sensor_mode 0 &&
	run 1 "${C[@]}" sweep && grep -q "^node 1: sweep: rejected: no-sensor$" "$tmp/out" &&
	pass "sweep with sensor_mode 0: rejected no-sensor, exit 1"
run 0 "${C[@]}" status && grep -q "^node 1: idle," "$tmp/out" && pass "nothing changed by the refusals"
tl_stop hs

# ---- 4. a sweep under a sensor fault names it ---------------------------------
# (10 counts of accelerometer noise: sensor-fault at rest; the node answers
# FaultActive and feederctl names the fault from its Heartbeat; the notice
# config-reset, set on every fresh board, is not one)
tl_host_sim noisy --seconds 120 --noise 10 || exit 1
CN=(--can "$CAN" --timeout-ms 3000)
tl_until '"$FC" "${CN[@]}" status 2>/dev/null | grep -q "faults sensor-fault"' noisy
run 1 "${CN[@]}" sweep && grep -qx "node 1: sweep: rejected: fault-active (sensor-fault: clear it with clear-faults once the cause is fixed)" "$tmp/out" &&
	pass "sweep with 10 counts of noise: $(cat "$tmp/out"), exit 1"

tl_end
