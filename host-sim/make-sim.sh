#!/bin/sh
# make sim: the firmware's control loop on host-sim drives the default
# feeder (model/params/chao2007.ini) up to 150 V at 250 Hz and runs until
# the simulated part has crossed the 34 mm platform, with live progress;
# then a summary beside the paper's figures and a plot
# (build/sim/feeder-sim.png) of platform and part motion and of the
# estimated against the true speed.
#
#   host-sim/make-sim.sh [BUILD_DIR]        (make sim calls it)
set -eu
build=${1:-build}
sim=$build/host/host-sim
model=$build/host/feeder-model
out=$build/sim
mkdir -p "$out"

echo "make sim: the firmware (firmware/, unchanged) on host-sim's simulated feeder"
echo "  model/params/chao2007.ini, 40 kHz tick, accelerometer noise 1 LSB; SetDrive 150 V 250 Hz, Enable;"
echo "  until the part has moved 34 mm (the paper's platform, Fig. 9a)"
"$sim" --voltage 150 --freq 250 --until-distance-mm 34 --seconds 30 --noise 1 --progress \
    --trace "$out/trace.csv" --trace-every 4 --json >"$out/summary.json"
"$model" traverse --length-mm 34 --voltage 150 --freq 250 --json >"$out/model-traverse.json"

# True speed from the part's position: 20 ms bins (5 drive periods).
awk -F, 'NR > 1 { t = $1; x = $11; b = int(t / 0.02 + 1e-9);
                  if (b != cur) { if (cur >= 0 && n) printf "%.3f,%.4f,%.4f\n", (cur + 0.5) * 0.02, (x - x0) / 0.02, se / n;
                                  cur = b; x0 = x; se = 0; n = 0 }
                  se += $12; n++ }
         BEGIN { cur = -1 }' "$out/trace.csv" >"$out/speed.csv"

python3 - "$out/summary.json" "$out/model-traverse.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
m = json.load(open(sys.argv[2]))
t = s["reached_distance_s"]
print()
print("summary (host-sim --json: %s)" % sys.argv[1])
print("  simulated %.3f s (%d ticks at %d Hz) at %.0f ns per tick with the trace written: %.0fx real time"
      % (s["seconds"], s["ticks"], s["tick_hz"], s["ns_per_tick"], 1e9 / s["ns_per_tick"] / s["tick_hz"]))
note = ", notices config-reset (nothing stored: defaults in use)" if "config-reset" in s.get("notice_names", "") else ""
print("  state %s, faults %s%s; drive %.1f V at %.2f Hz" % (s["state"], s["fault_names"], note, s["voltage_v"], s["freq_hz"]))
print("                                 this run     model (steady)   paper")
print("  time over 34 mm (s)           %8.3f     %8.4f          4.96 predicted, 5.01 measured"
      % (t, m["time_s"]))
print("  speed (mm/s), last second:")
print("    true part                   %8.3f     %8.3f          6.85 (150 V, 250 Hz)" % (s["true_speed_mm_s"], m["speed_mm_s"]))
print("    firmware estimate           %8.3f" % s["estimated_speed_mm_s"])
print("  platform amplitude (um):")
print("    true                        %8.3f" % s["true_amplitude_um"])
print("    firmware observer           %8.3f" % s["observer_amplitude_um"])
print("  the run starts from rest: the 150 ms ramp at 1000 V/s and the first cycles cost %.3f s"
      % (t - m["time_s"]))
PY

if command -v gnuplot >/dev/null 2>&1; then
    gnuplot -e "TRACE='$out/trace.csv'; SPEED='$out/speed.csv'; OUT='$out/feeder-sim.png'" host-sim/plots/sim.gp
    echo "  plot: $out/feeder-sim.png (trace: $out/trace.csv)"
else
    echo "  (no gnuplot: no plot; the trace is $out/trace.csv)"
fi
