#!/bin/bash
# bench-commission.sh - make bench: the time to commission a feeder. host-sim
# on the 280 Hz test plant (tests/params/plants/plant-280hz-heavy-weak.ini)
# over slcan-tcp in real time, the stock image; `feederctl commission
# --params model/params/chao2007.ini --json` with the default sweep. Prints
# the sweep's feeder time (SweepStart to SweepResult in host-sim's bus log)
# and feederctl's real times: the sweep, the fit and the set's generation
# (in process), the upload and activation, the whole command. A figure, not
# a pass/fail test (a loaded machine makes it slower, not wrong).
. "$(dirname "$0")/../lib/lib.sh"
PLANT=tests/params/plants/plant-280hz-heavy-weak.ini
tmp=$T
tl_host_sim hs --seconds 120 --noise 1 --plant-params "$PLANT" --can-log "$tmp/can.log" || exit 1
"$FC" --can "$CAN" commission --params model/params/chao2007.ini --json >"$tmp/c.json" 2>/dev/null || {
	echo "bench-commission: commission failed: $(cat "$tmp/c.json")"
	exit 1
}
tl_stop hs
/usr/bin/python3 - "$tmp/c.json" "$tmp/can.log" <<'PY'
import json, sys
c = json.load(open(sys.argv[1]))
t0 = t1 = None
for line in open(sys.argv[2]):
    f = line.split()
    if line.startswith("#") or len(f) < 3:
        continue
    if f[1] == "h>n" and f[2].startswith("028#"):
        t0 = float(f[0])
    elif f[1] == "n>h" and f[2].startswith("037#") and t0 is not None:
        t1 = float(f[0])
print("commissioning the 280 Hz plant (feederctl commission, default sweep of %d points, slcan-tcp, real time): "
      "sweep %.2f s feeder time (%.2f s real), fit + set %.3f s, upload + activate + read back %.2f s, "
      "whole command %.2f s; resonance %.2f Hz measured, %.2f Hz fitted" %
      (c["points"], t1 - t0, c["sweep_s"], c["fit_s"], c["upload_s"], c["total_s"], c["resonance_hz"],
       c["fitted_resonance_hz"]))
PY
