#!/bin/bash
# test_closed_loop_e2e.sh - the closed loop end to end over CAN:
# host-sim --can slcan-tcp --seconds S --json (the default feeder, the
# accelerometer with 1 LSB of noise), commanded by feederctl set-speed
# 10 mm/s at 250 Hz and start; feederctl status --json read while it runs;
# host-sim stopped by SIGTERM prints its JSON object (the true part). The
# true part speed (host-sim) against what the feeder reported over CAN
# (feederctl status --json): both within 5 % of 10 mm/s and of each other;
# mode speed, not saturated; a refused SetSpeed (speed 0 is below lift-off:
# out-of-range, exit 1) changes nothing.
# Usage: tests/e2e/test_closed_loop_e2e.sh (needs build/host/host-sim, feederctl).
. "$(dirname "$0")/../lib/lib.sh"
for b in "$HS" "$FC"; do
	[ -x "$b" ] || { echo "FAIL: $b not built (make $b)"; exit 1; }
done
tmp=$T
tl_host_sim hs --seconds 600 --json --noise 1 --can-log "$tmp/can.log" || exit 1
C=(--can "$CAN")

"$FC" "${C[@]}" set-speed --mm-s 0.001 --freq 250 >"$tmp/o" 2>&1
rc=$?
[ "$rc" -eq 2 ] && pass "set-speed 0.001 mm/s: 0 at 0.01 mm/s: exit 2 ($(cat "$tmp/o"))" || fail "set-speed 0.001: exit $rc: $(cat "$tmp/o")"
"$FC" "${C[@]}" set-speed --mm-s 600 --freq 250 >"$tmp/o" 2>&1
rc=$?
if [ "$rc" -eq 1 ] && grep -q "rejected: out-of-range: not reachable at 250.00 Hz within vmax_dV 250.0 V and the motion limit$" "$tmp/o"; then
	pass "set-speed 600 mm/s (beyond the speed table at 250 Hz): $(cat "$tmp/o")"
else
	fail "set-speed 600: exit $rc: $(cat "$tmp/o")"
fi
"$FC" "${C[@]}" set-speed --mm-s 10 --freq 250 >"$tmp/o" 2>&1 && grep -q "^node 1: set-speed 10.00 mm/s 250.00 Hz ramp 0 ms: accepted$" "$tmp/o" &&
	pass "set-speed 10 mm/s at 250 Hz: $(cat "$tmp/o")" || fail "set-speed: $(cat "$tmp/o")"
# the command timeout off: the closed loop is the subject here (a loaded
# machine may leave more than its 1 s between two commands)
"$FC" "${C[@]}" set-param cmd_timeout_ms 0 >"$tmp/o" 2>&1 || fail "set-param cmd_timeout_ms 0: $(cat "$tmp/o")"
"$FC" "${C[@]}" start >"$tmp/o" 2>&1 || fail "start: $(cat "$tmp/o")"
# let it settle for 3 s of feeder time, then read it
tl_feeder_wait "$tmp/can.log" 3.0 hs
"$FC" "${C[@]}" status --json >"$tmp/st.json" 2>&1 || fail "status --json: $(cat "$tmp/st.json")"
"$FC" "${C[@]}" status >"$tmp/st.txt" 2>&1
tl_stop hs
hs_rc=$?
[ "$hs_rc" -eq 0 ] || fail "host-sim exit $hs_rc after SIGTERM: $(cat "$tmp/hs.err")"
tail -1 "$tmp/hs.out" >"$tmp/hs.json"
if $PY - "$tmp/st.json" "$tmp/hs.json" <<'PY'; then
import json, sys
st = json.load(open(sys.argv[1]))
hs = json.load(open(sys.argv[2]))
need = ["state", "mode", "faults", "voltage_v", "freq_hz", "amplitude_um", "speed_mm_s", "resonance_hz", "saturated"]
missing = [k for k in need if k not in st]
true_v, rep_v = hs["true_speed_mm_s"], st["speed_mm_s"]
print(f"  feederctl status --json: {json.dumps({k: st[k] for k in need if k in st})}")
print(f"  host-sim JSON after SIGTERM: true speed {true_v:.3f} mm/s, estimated {hs['estimated_speed_mm_s']:.3f}, "
      f"true amplitude {hs['true_amplitude_um']:.3f} um, mode {hs['mode']}, {hs['seconds']:.2f} s run")
ok = (not missing and st["state"] == "running" and st["mode"] == "speed" and st["saturated"] is False
      and abs(true_v - 10) <= 0.5 and abs(rep_v - 10) <= 0.5 and abs(rep_v - true_v) <= 0.05 * true_v
      and hs["mode"] == "speed" and abs(st["resonance_hz"] - 330) <= 3.3 and st["freq_hz"] == 250)
if missing:
    print("  missing keys:", missing)
sys.exit(0 if ok else 1)
PY
	pass "true part speed (host-sim JSON at SIGTERM) and the reported one (feederctl status --json) within 5 % of 10 mm/s and of each other"
else
	fail "closed loop over CAN: status $(cat "$tmp/st.json"); host-sim $(cat "$tmp/hs.json")"
fi
grep -q "^node 1: loop speed, setpoint 10.00, " "$tmp/st.txt" && pass "status: $(tr '\n' '|' <"$tmp/st.txt")" ||
	fail "status text: $(cat "$tmp/st.txt")"
tl_name="closed loop e2e"
tl_end
