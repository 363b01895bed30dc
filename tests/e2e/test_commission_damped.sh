#!/bin/bash
# test_commission_damped.sh - a damped feeder (first-mode damping ratio
# 0.30, tests/params/plants/plant-300hz-damped-03.ini) commissions end to
# end over CAN: host-sim on slcan-tcp with the stock image (built-in set,
# 330 Hz, damping 0.06), `feederctl commission --json`: exit 0, the fitted
# damping ratio within 5 % of the plant's (feeder-model modes), the fitted
# resonance within 0.5 % of the plant's FRF peak, the firmware's measured
# peak within 3 % (the peak of so damped a mode is broad: 299.1 to 303.7 Hz
# in three runs), and the node
# running the uploaded set (DeviceInfo: id, CRC, stored). The generator's
# range up to damping 0.5 is unit-tested (tests/firmware/test_coeff_set.c);
# this is the one run through the sweep, the fit and the upload.
# Cost: about 15 s of real time (the sweep in host-sim's real time), about 2
# s of CPU (host-sim and the fit).
. "$(dirname "$0")/../lib/lib.sh"
BASE=model/params/chao2007.ini
PLANT=tests/params/plants/plant-300hz-damped-03.ini
for b in "$HS" "$FC" "$FM"; do
	[ -x "$b" ] || { echo "FAIL: $b not built (make $b)"; exit 1; }
done
"$FM" modes --params "$PLANT" --json >"$T/modes.json" || { echo "FAIL: feeder-model modes"; exit 1; }
tl_host_sim hs --seconds 600 --noise 1 --plant-params "$PLANT" --can-log "$T/can.log" || exit 1
C=(--can "$CAN" --timeout-ms 5000)
"$FC" "${C[@]}" commission --params "$BASE" --out "$T/fitted.ini" --json >"$T/comm.json" 2>"$T/comm.err"
rc=$?
"$FC" "${C[@]}" info --json >"$T/info.json" 2>&1
if [ "$rc" -eq 0 ] && $PY - "$T" <<'PY'; then
import json, sys
d = sys.argv[1]
c = json.load(open(d + "/comm.json"))
info = json.load(open(d + "/info.json"))
m = json.load(open(d + "/modes.json"))
peak, zeta = m["resonance_hz"], m["damping_ratio"][0]
e_meas = 100 * (c["resonance_hz"] - peak) / peak
e_fit = 100 * (c["fitted_resonance_hz"] - peak) / peak
e_zeta = 100 * (c["zeta1"] - zeta) / zeta
print("  plant: FRF peak %.2f Hz, first-mode damping %.4f; measured peak %.2f Hz (%+.2f %%), fitted %.2f Hz "
      "(%+.3f %%), fitted damping %.4f (%+.2f %%), residual %.2f %%; set 0x%08X running (%s)" %
      (peak, zeta, c["resonance_hz"], e_meas, c["fitted_resonance_hz"], e_fit, c["zeta1"], e_zeta,
       100 * c["residual"], c["set_id"], info["set_source"]))
ok = (abs(e_zeta) <= 5 and abs(e_fit) <= 0.5 and abs(e_meas) <= 3 and info["set_source"] == "stored"
      and info["set_id"] == c["set_id"] and info["set_crc"] == c["set_crc"])
sys.exit(0 if ok else 1)
PY
	pass "damping 0.30 commissioned over CAN: fitted damping within 5 %, resonance within 0.5 %, the set running"
else
	fail "commission exit $rc: $(cat "$T/comm.json" "$T/comm.err" | grep -v '^upload:'); info $(cat "$T/info.json")"
fi
tl_end
