#!/bin/sh
# feeder-model's command line: bad input is refused with one line on stderr,
# exit status 2 and nothing on stdout; --json output carries the fixed keys.
set -u
B=${FEEDER_MODEL:-build/host/feeder-model}
. "$(dirname "$0")/../lib/lib.sh"

# has_keys JSON KEY...: the object parses and has every key
has_keys() {
    json=$1; shift
    if printf '%s' "$json" | $PY -c '
import json, sys
o = json.load(sys.stdin)
missing = [k for k in sys.argv[1:] if k not in o]
sys.exit(1 if missing else 0)' "$@"; then ok; else bad "keys $* in $json"; fi
}

refused
refused nosuch
refused modes --bogus
refused modes --modes
refused modes --modes 9
refused modes --modes x
refused frf --from 10 --to 5 --points 10
refused frf --from 10 --to 50
refused frf --from 10 --to 50 --points 1
refused amplitude --voltage -5 --freq 250
refused amplitude --voltage 150 --freq 0
refused amplitude --voltage 150 --freq -3
refused amplitude --voltage abc --freq 250
refused amplitude --voltage 150
refused speed --voltage 150 --freq 250 extra
refused speed --voltage 150 --voltage 150 --freq 250
refused transport --amplitude-um 10 --freq 250 --alpha-deg 95
refused transport --amplitude-um 10 --freq 250 --restitution 1
refused traverse --length-mm -1 --voltage 150 --freq 250
refused calibrate --resonance-hz 330 --speed-point 150,250 --out "$T/x.ini"
refused calibrate --resonance-hz 330 --speed-point 150,250,6.85
refused speed --voltage 150 --freq 250 --params /nonexistent.ini

# a broken parameter file: one line naming file, line and key
sed 's/^tilt_deg = 15/tilt_deg = 95/' model/params/chao2007.ini >"$T/bad.ini"
refused speed --voltage 150 --freq 250 --params "$T/bad.ini"
if grep -q "bad.ini:[0-9]*: \[beam\] tilt_deg" "$T/err"; then ok; else bad "param error text: $(cat "$T/err")"; fi

has_keys "$("$B" modes --json)" modes_hz resonance_hz
has_keys "$("$B" frf --from 50 --to 400 --points 8 --json)" freq_hz gain_um_per_V phase_deg
has_keys "$("$B" amplitude --voltage 150 --freq 250 --json)" tip_amplitude_um horizontal_um vertical_um throw_number
has_keys "$("$B" speed --voltage 150 --freq 250 --json)" speed_mm_s tip_amplitude_um throw_number
has_keys "$("$B" transport --amplitude-um 17 --freq 250 --json)" speed_mm_s throw_number
has_keys "$("$B" traverse --length-mm 34 --voltage 150 --freq 250 --json)" time_s speed_mm_s

# modes --modes N gives N frequencies
n=$("$B" modes --modes 5 --json | $PY -c 'import json,sys; print(len(json.load(sys.stdin)["modes_hz"]))')
[ "$n" = 5 ] && ok || bad "modes --modes 5 gave $n"

# frf --csv: header plus N rows
rows=$("$B" frf --from 50 --to 400 --points 7 --csv | wc -l)
[ "$rows" = 8 ] && ok || bad "frf --csv rows $rows"

# calibrate writes a loadable file reproducing the shipped set
"$B" calibrate --params model/params/chao2007-table1.ini --resonance-hz 330 --speed-point 150,250,6.85 \
    --out "$T/cal.ini" --json >"$T/cal.json" && ok || bad "calibrate failed"
has_keys "$(cat "$T/cal.json")" leaf_spring_stiffness_factor moment_per_volt_factor
v=$("$B" speed --voltage 150 --freq 250 --params "$T/cal.ini" --json |
    $PY -c 'import json,sys; print(round(json.load(sys.stdin)["speed_mm_s"], 6))')
[ "$v" = 6.85 ] && ok || bad "calibrated speed $v"

# ---- fit, fit-speed, sweep ----
# A plant unlike the default: heavier platform, softer spring, weaker patches.
sed -e 's/^platform_g = .*/platform_g = 130/' -e 's/^leaf_spring_stiffness_factor = .*/leaf_spring_stiffness_factor = 18/' \
    -e 's/^moment_per_volt_factor = .*/moment_per_volt_factor = 0.9/' -e 's/^rayleigh_b_s = .*/rayleigh_b_s = 9e-5/' \
    model/params/chao2007.ini >"$T/plant.ini"
plant_res=$("$B" modes --params "$T/plant.ini" --json | $PY -c 'import json,sys; print(json.load(sys.stdin)["resonance_hz"])')
"$B" sweep --params "$T/plant.ini" --from 165 --to 380 --points 80 >"$T/sweep.csv" && ok || bad "sweep failed"
[ "$(head -1 "$T/sweep.csv")" = "freq_hz,gain_m_s2_per_V,phase_deg" ] && ok || bad "sweep header $(head -1 "$T/sweep.csv")"
"$B" fit --sweep "$T/sweep.csv" --out "$T/fit.ini" --plot "$T/sweep.png" --json >"$T/fit.json" && ok || bad "fit failed: $(cat "$T/fit.json")"
has_keys "$(cat "$T/fit.json")" sweep_peak_hz fitted_resonance_hz leaf_spring_stiffness_factor moment_per_volt_factor \
    residual stiffness_ratio_sigma moment_ratio_sigma damping_ratio_factor_sigma
[ -s "$T/sweep.png" ] && ok || bad "fit --plot wrote no PNG"
# the fitted file loads and has the plant's resonance (within 0.5 %)
fit_res=$("$B" modes --params "$T/fit.ini" --json | $PY -c 'import json,sys; print(json.load(sys.stdin)["resonance_hz"])')
$PY -c "import sys; sys.exit(0 if abs($fit_res / $plant_res - 1) < 0.005 else 1)" && ok ||
    bad "fitted resonance $fit_res, plant $plant_res"
grep -q "^# Fitted by: feeder-model fit --params .* --sweep $T/sweep.csv" "$T/fit.ini" && ok || bad "fit header"
grep -q "^# Residual: " "$T/fit.ini" && ok || bad "fit header: no residual"
# the fitted file generates firmware coefficients at the fitted resonance
"$B" codegen --params "$T/fit.ini" --out "$T/coeffs.c" >/dev/null && ok || bad "codegen on the fitted file"
want=$($PY -c "print(round($fit_res * 100))")
grep -q "resonance_cHz = $want," "$T/coeffs.c" && ok || bad "codegen resonance: $(grep -o 'resonance_cHz = [0-9]*' "$T/coeffs.c"), want $want"
# reproducible: the same sweep gives the same file
"$B" fit --sweep "$T/sweep.csv" --out "$T/fit2.ini" >/dev/null && cmp -s "$T/fit.ini" "$T/fit2.ini" && ok || bad "fit not reproducible"

# refused: nothing written, one line, exit 2
refused fit --sweep "$T/sweep.csv"
refused fit --out "$T/x.ini"
refused fit --sweep /nonexistent.csv --out "$T/x.ini"
refused fit --sweep "$T/sweep.csv" --out /nonexistent/dir/x.ini
refused fit --sweep "$T/sweep.csv" --out "$T/noplot.ini" --plot /nonexistent/dir/x.png
[ ! -e "$T/noplot.ini" ] && ok || bad "fit with a failed plot wrote its file"
refused sweep --from 100 --to 50 --points 10
refused fit-speed --voltage 150 --freq 250 --out "$T/x.ini"
refused fit-speed --voltage 150 --freq 250 --speed-mm-s 7 --out "$T/x.ini" --parameter mass
refused fit-speed --voltage 150 --freq 250 --speed-mm-s 5000 --out "$T/x.ini"
refused fit-speed --voltage 20 --freq 250 --speed-mm-s 5 --out "$T/x.ini"
# crafted sweeps, each with its reason
sweep_refused() { # NAME REASON: $T/$NAME.csv refused with REASON in the message, no output file
    refused fit --sweep "$T/$1.csv" --out "$T/$1.ini"
    grep -q "$2" "$T/err" && ok || bad "$1: expected '$2' in: $(cat "$T/err")"
    [ ! -e "$T/$1.ini" ] && [ ! -e "$T/$1.ini.tmp" ] && ok || bad "$1: a file was written"
}
head -6 "$T/sweep.csv" >"$T/few.csv"
sweep_refused few "at least"
head -30 "$T/sweep.csv" >"$T/edge.csv"            # stops below the resonance
sweep_refused edge "no peak inside"
awk -F, 'NR == 1 { print; next } { printf "%s,%.4f,%s\n", $1, 1 + 0.01 * (NR % 3), $3 }' "$T/sweep.csv" >"$T/flat.csv"
sweep_refused flat "flat response"
awk -F, 'NR == 1 { print; next } { printf "%s,%s,90\n", $1, $2 }' "$T/sweep.csv" >"$T/nophase.csv"
sweep_refused nophase "does not turn"
awk -F, 'NR == 1 { print; next } { printf "%s,%.6g,%s\n", $1, $2 * (1 + 0.4 * ((NR * 7919) % 11 - 5) / 5), $3 }' "$T/sweep.csv" >"$T/noisy.csv"
sweep_refused noisy "residual"
awk -F, 'NR == 1 { print; next } { printf "%s,%.6g,%s\n", $1, $2 * 50, $3 }' "$T/sweep.csv" >"$T/absurd.csv"
sweep_refused absurd "outside 0.1..10"
sed '5s/,[^,]*,/,abc,/' "$T/sweep.csv" >"$T/nan.csv"
sweep_refused nan "nan.csv:5: gain: 'abc' is not a number"
sed '1s/.*/freq,gain,phase/' "$T/sweep.csv" >"$T/hdr.csv"
sweep_refused hdr "hdr.csv:1: expected the header"
sed '7s/$/,20,1/' "$T/sweep.csv" >"$T/cols.csv"
sweep_refused cols "cols.csv:7: more than 3 columns"

# fit-speed: a tilted plant's timed speed gives its tilt back
sed 's/^tilt_deg = 15/tilt_deg = 18/' model/params/chao2007.ini >"$T/tilted.ini"
S=$("$B" speed --params "$T/tilted.ini" --voltage 150 --freq 250 --json | $PY -c 'import json,sys; print(json.load(sys.stdin)["speed_mm_s"])')
"$B" fit-speed --voltage 150 --freq 250 --speed-mm-s "$S" --out "$T/speed.ini" --json >"$T/speed.json" && ok || bad "fit-speed failed"
has_keys "$(cat "$T/speed.json")" parameter value speed_mm_s base_speed_mm_s
t=$($PY -c 'import json,sys; print(round(json.load(open(sys.argv[1]))["value"], 3))' "$T/speed.json")
[ "$t" = 18.0 ] && ok || bad "fit-speed tilt $t"
v=$("$B" speed --params "$T/speed.ini" --voltage 180 --freq 240 --json | $PY -c 'import json,sys; print(json.load(sys.stdin)["speed_mm_s"])')
w=$("$B" speed --params "$T/tilted.ini" --voltage 180 --freq 240 --json | $PY -c 'import json,sys; print(json.load(sys.stdin)["speed_mm_s"])')
$PY -c "import sys; sys.exit(0 if abs($v / $w - 1) < 0.05 else 1)" && ok || bad "fit-speed: $v against $w mm/s at 180 V 240 Hz"
# --parameter restitution: a plant with restitution 0.6 gives 0.6 back
sed 's/^restitution = 0.3/restitution = 0.6/' model/params/chao2007.ini >"$T/bouncy.ini"
S=$("$B" speed --params "$T/bouncy.ini" --voltage 150 --freq 250 --json | $PY -c 'import json,sys; print(json.load(sys.stdin)["speed_mm_s"])')
e=$("$B" fit-speed --voltage 150 --freq 250 --speed-mm-s "$S" --out "$T/e.ini" --parameter restitution --json |
    $PY -c 'import json,sys; print(round(json.load(sys.stdin)["value"], 4))')
[ "$e" = 0.6 ] && ok || bad "fit-speed --parameter restitution gave $e"
grep -q "^restitution = 0.6" "$T/e.ini" && ok || bad "fit-speed restitution not in the file"
# codegen --blob (coefficient sets): the file, the id, refusals
refused codegen
refused codegen --blob "$T/s.bin" --set-id -1
refused codegen --blob "$T/s.bin" --set-id 0x100000000
refused codegen --blob "$T/s.bin" --set-id 12abc
refused codegen --out "$T/h.h" --set-id 5
refused codegen --blob "$T/s.bin" --tick-hz 10000
[ ! -e "$T/s.bin" ] && ok || bad "a refused codegen --blob left a file"
"$B" codegen --blob "$T/s.bin" --set-id 0xC0FFEE --json >"$T/cg.json" && ok || bad "codegen --blob failed"
has_keys "$(cat "$T/cg.json")" set_id set_crc blob resonance_hz tick_hz
id=$($PY -c 'import json,sys; print(json.load(open(sys.argv[1]))["set_id"])' "$T/cg.json")
[ "$id" = 12648430 ] && ok || bad "codegen --set-id 0xC0FFEE gave id $id"
size=$(wc -c <"$T/s.bin")
[ "$size" = 8660 ] && ok || bad "blob of $size bytes"
magic=$(head -c 4 "$T/s.bin")
[ "$magic" = FCS1 ] && ok || bad "blob magic '$magic'"
# a stiff feeder (first mode 400 Hz): its third mode (10.7 kHz) is above the
# firmware's modal format (10.4 kHz) and left out of the set, not refused
"$B" codegen --params tests/params/plants/plant-400hz-light-stiff.ini --blob "$T/s400.bin" >"$T/out" 2>&1 &&
    grep -q ", 2 modes at 40000 Hz, resonance 400.00 Hz" "$T/out" && ok || bad "codegen on the 400 Hz plant: $(cat "$T/out")"
"$B" codegen --blob "$T/s3.bin" >"$T/out" 2>&1 && grep -q ", 3 modes at 40000 Hz" "$T/out" && ok ||
    bad "codegen on the default: $(cat "$T/out")"

# ---- speed: the other motions at a point; hysteresis: both branches ----
BOUNCY=tests/params/plants-speed/plant-restitution-0.6.ini
has_keys "$("$B" speed --voltage 150 --freq 250 --json)" motions multi_motion
# the paper's part at its operating point: one motion, no line about more
m=$("$B" speed --voltage 150 --freq 250 --json | $PY -c '
import json, sys
o = json.load(sys.stdin)
print(o["multi_motion"], len(o["motions"]), o["motions"][0]["motion"], o["motions"][0]["speed_mm_s"] == o["speed_mm_s"])')
[ "$m" = "False 1 rests True" ] && ok || bad "speed 150 V on the paper's feeder: $m"
"$B" speed --voltage 150 --freq 250 | grep -q "more than one motion" && bad "speed 150 V: a second motion printed" || ok
# the bouncy part at 140 V / 250 Hz: resting at 2.65 mm/s, or bouncing once a cycle
m=$("$B" speed --params "$BOUNCY" --voltage 140 --freq 250 --json | $PY -c '
import json, sys
o = json.load(sys.stdin)
b = o["motions"][1]
print(o["multi_motion"], len(o["motions"]), b["motion"], b["speed_mm_s"], b["period_cycles"], b["impacts_per_period"])')
[ "$m" = "True 2 bounces None 1 1" ] && ok || bad "speed 140 V on the bouncy plant: $m"
"$B" speed --params "$BOUNCY" --voltage 140 --freq 250 | grep -q "^more than one motion here (2)" && ok ||
    bad "speed 140 V bouncy: no line about the second motion"

# hysteresis on the bouncy plant at 250 Hz: the band covers 120..160 V
"$B" hysteresis --params "$BOUNCY" --freq 250 --from 100 --to 200 --step 2 --json --plot "$T/hyst.png" >"$T/hyst.json" &&
    ok || bad "hysteresis failed"
has_keys "$(cat "$T/hyst.json")" freq_hz from_v to_v step_v tol_mm_s settle_cycles dwell_cycles turn \
    turn_entered_bounce points bands plot
[ -s "$T/hyst.png" ] && ok || bad "hysteresis --plot wrote no PNG"
m=$($PY -c '
import json, sys
o = json.load(open(sys.argv[1]))
pts = o["points"]
keys = all(set(p) >= {"voltage_v", "throw_number", "up", "down"} and
           all(set(p[b]) >= {"motion", "speed_mm_s", "period_cycles", "impacts_per_period", "cycles"} for b in ("up", "down"))
           for p in pts)
at = {p["voltage_v"]: p for p in pts}
band = [b for b in o["bands"] if b["from_v"] <= 120 and b["to_v"] >= 160]
print(len(pts), keys, len(band), round(float(at[120]["up"]["speed_mm_s"]), 2), at[120]["down"]["motion"],
      round(at[140]["up"]["speed_mm_s"], 2), round(at[160]["up"]["speed_mm_s"], 2), o["turn_entered_bounce"])' "$T/hyst.json")
[ "$m" = "51 True 1 0.0 bounces 2.65 14.79 True" ] && ok || bad "hysteresis on the bouncy plant: $m"
# the text: both branches and the band
"$B" hysteresis --params "$BOUNCY" --freq 250 --from 100 --to 200 --step 2 >"$T/hyst.txt" &&
    grep -q "^  108.000 .. 200.000 V: up 0.0000 .. 24.9276 mm/s, down 24.9273 .. 24.9273 mm/s" "$T/hyst.txt" && ok || bad "hysteresis text: $(tail -3 "$T/hyst.txt")"
# the paper's feeder over its working range up to 230 V: no band (150 V included)
m=$("$B" hysteresis --freq 250 --from 100 --to 230 --step 2 --json | $PY -c '
import json, sys
o = json.load(sys.stdin)
print(len(o["bands"]), [p["up"]["speed_mm_s"] == p["down"]["speed_mm_s"] for p in o["points"] if p["voltage_v"] == 150])')
[ "$m" = "0 [True]" ] && ok || bad "hysteresis on the paper's feeder: $m"
"$B" hysteresis --freq 250 --from 100 --to 230 --step 2 | grep -q "^no band" && ok || bad "hysteresis text: no 'no band'"
# refused: one line, exit 2, nothing on stdout (and no plot)
refused hysteresis --freq 250 --from 200 --to 100
refused hysteresis --freq 250 --from 150 --to 150
refused hysteresis --from 100 --to 200
refused hysteresis --freq 250 --to 200
refused hysteresis --freq 0 --from 100 --to 200
refused hysteresis --freq 250 --from -1 --to 200
refused hysteresis --freq 250 --from 100 --to 200 --step 0
refused hysteresis --freq 250 --from 100 --to 200 --step 0.01
refused hysteresis --freq 250 --from 100 --to 200 --step x
refused hysteresis --freq 250 --from 100 --to 200 --tol-mm-s 0
refused hysteresis --freq 250 --from 100 --to 200 --settle-cycles 5
refused hysteresis --freq 250 --from 100 --to 200 --dwell-cycles -1
refused hysteresis --freq 250 --from 100 --to 200 --turn sideways
refused hysteresis --freq 250 --from 100 --to 200 --bogus
refused hysteresis --freq 250 --from 100 --to 200 --plot /nonexistent/dir/h.png
refused hysteresis --freq 250 --from 100 --to 200 --json --plot /nonexistent/dir/h.png
refused hysteresis --freq 250 --from 100 --to 200 --params /nonexistent.ini
refused hysteresis --freq 250 --from 100 --to 200 extra

tl_end
