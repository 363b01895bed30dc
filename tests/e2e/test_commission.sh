#!/bin/bash
# test_commission.sh - `feederctl commission --json` end to end over
# host-sim's slcan-tcp with the stock image (built-in coefficients, 330 Hz),
# on test plants of tests/params/plants/ (what commissioning must show),
# every plant in parallel (host-sim --can runs in real time, ~30 s each):
#   1. commission --params model/params/chao2007.ini --out FITTED.ini --json:
#      the keys, the measured resonance (the firmware's SweepResult) and the
#      fitted one within 0.5 % of the plant's FRF peak (feeder-model modes
#      --params PLANT), the fitted model's gain (amplitude per volt) at both
#      drive frequencies within 2 % of the plant's, the sweep within 15 s of
#      feeder time (SweepStart to SweepResult in host-sim's --can-log), the
#      node running the uploaded set (DeviceInfo: id, CRC);
#   2. open loop at two operating points that move the part, with the
#      accelerometer and without it (sensor_mode 0): the observer amplitude
#      and the estimated speed the feeder reports over CAN (feederctl status
#      --json, the mean of 4 reads over the last second of 3 s at the point)
#      against the true part: within 1 % and within 5 % (or 0.3 mm/s). The
#      true part at a point is host-sim's own (--json, mean over the last
#      second) on the same plant driven the same way in virtual time, its
#      firmware on FITTED.ini's coefficients (host-sim --params: the same
#      numbers as the uploaded set; the supervisor's motion limit and sensor
#      check use them); the CAN run's own truth at the end (SIGTERM, the
#      last point) is checked against it (within 1 %);
#   3. a sweep the fit refuses (9 points: fewer than 10) and one without a
#      peak in range: exit 1, the reason, nothing uploaded (DeviceInfo
#      unchanged). Run on the first plant only.
# Every point of 2 starts from rest, as its reference does (host-sim in
# virtual time from power-up): Stop, the drive idle (outputs off), 0.5 s of
# feeder time for the part to settle, then SetDrive and Enable; it is read
# after 2 s of feeder time (tl_feeder_wait on host-sim's --can-log: a loaded
# machine slows host-sim's real time, never the point's settling).
# tests/e2e/test_commission_speed.sh (calibrate-speed) is a test of its own
# (make test runs the two side by side).
# Usage: [KEEP=1] tests/e2e/test_commission.sh [NAME ...] (NAME: a plant of
# the table below; default the two that differ most, 260hz-heavy-damped and
# 400hz-light-stiff; `make test-commission-all` gives all five, and the
# speed test).
. "$(dirname "$0")/../lib/lib.sh"
BASE=model/params/chao2007.ini
for b in "$HS" "$FC" "$FM"; do
	[ -x "$b" ] || { echo "FAIL: $b not built (make $b)"; exit 1; }
done
# plant: two operating points V/F that move the part (throw number 1.1..2),
# below the resonance guard of the commissioned set (0.95 x resonance)
declare -A OPS=(
	[260hz-heavy-damped]="150 230 120 240"
	[280hz-heavy-weak]="150 240 100 250"
	[300hz-lightly-damped]="150 230 100 250"
	[360hz-stiff-strong]="180 250 150 270"
	[400hz-light-stiff]="200 280 180 300"
)
PLANTS=("$@")
[ ${#PLANTS[@]} -eq 0 ] && PLANTS=(260hz-heavy-damped 400hz-light-stiff)
for n in "${PLANTS[@]}"; do
	[ -n "${OPS[$n]:-}" ] || { echo "FAIL: unknown plant '$n' (known: ${!OPS[*]})"; exit 1; }
done
# ---- bad arguments: exit 2, one line on stderr, nothing sent (nothing listens) ----
free_port=$(tl_free_port)
bad=0
while IFS= read -r args; do
	# shellcheck disable=SC2086
	"$FC" --can "slcan-tcp:127.0.0.1:$free_port" $args >"$T/out" 2>"$T/err"
	rc=$?
	if [ "$rc" -ne 2 ] || [ -s "$T/out" ] || [ "$(wc -l <"$T/err")" -ne 1 ]; then
		echo "FAIL: bad arguments '$args': exit $rc, stdout '$(cat "$T/out")', stderr '$(cat "$T/err")'"
		bad=$((bad + 1))
	fi
done <<EOA
commission
commission --params /nonexistent.ini
commission --params tests/e2e/test_commission.sh
commission --params $BASE --from 300 --to 200
commission --params $BASE --freq 250
commission --params $BASE --plot it's.png
commission --params $BASE --restart
calibrate-speed --params $BASE
calibrate-speed --mm-s 5
calibrate-speed --params $BASE --mm-s 0
calibrate-speed --params $BASE --mm-s abc
calibrate-speed --params $BASE --mm-s 5 --voltage 150
calibrate-speed --params $BASE --mm-s 5 --voltage -1 --freq 250
calibrate-speed --params $BASE --mm-s 5 --plot x.png
--node 0 commission --params $BASE
sweep --params $BASE
status --out x.ini
EOA
[ "$bad" -eq 0 ] && echo "PASS: commission / calibrate-speed: bad arguments: exit 2, one line on stderr, nothing sent"
[ "$bad" -eq 0 ] || exit 1

one_plant() {
	local name=$1 d=$T/$1
	local plant=tests/params/plants/plant-$name.ini
	local -a op
	read -r -a op <<<"${OPS[$name]}"
	mkdir -p "$d"
	local fails=0
	fail() { echo "FAIL: $name: $*"; fails=$((fails + 1)); }
	pass() { echo "PASS: $name: $*"; }
	"$FM" modes --params "$plant" --json >"$d/modes.json"
	tl_host_sim "$name" --seconds 600 --json --noise 1 --plant-params "$plant" --can-log "$d/can.log" || return 1
	local log=$d/can.log
	C=(--can "$CAN" --timeout-ms 5000)
	F() { "$FC" "${C[@]}" "$@"; }
	# N status reads 0.25 s of feeder time apart, into FILE
	reads() {
		: >"$2"
		for _ in $(seq "$1"); do
			tl_feeder_wait "$log" 0.25 "$name" || fail "host-sim's clock stopped"
			F status --json >>"$2" || fail "status --json: $(tail -1 "$2")"
		done
	}
	# from rest (the header): stopped, idle, 0.5 s of feeder time
	rest() {
		F stop >/dev/null 2>&1 || fail "stop"
		tl_until "F status --json 2>/dev/null | grep -q '\"state\": \"idle\"'" "$name" || fail "not idle after stop"
		tl_feeder_wait "$log" 0.5 "$name"
	}

	# ---- 3. refusals first (on the stock set), the first plant only ----
	if [ "$name" = "${PLANTS[0]}" ]; then
		F info --json >"$d/info0.json"
		F commission --params "$BASE" --from 200 --to 400 --step 25 --dwell-ms 60 --json \
			>"$d/r1.out" 2>"$d/r1.err"
		local rc1=$?
		F commission --params "$BASE" --from 150 --to 200 --step 5 --dwell-ms 60 --json \
			>"$d/r2.out" 2>"$d/r2.err"
		local rc2=$?
		F info --json >"$d/info1.json"
		if [ "$rc1" -eq 1 ] && grep -q "the fit refused the sweep (9 points.*at least 10 needed; nothing uploaded" "$d/r1.err" &&
			[ "$rc2" -eq 1 ] && grep -q "no resonance inside the range.*nothing uploaded" "$d/r2.err" &&
			[ ! -s "$d/r1.out" ] && [ ! -s "$d/r2.out" ] && cmp -s "$d/info0.json" "$d/info1.json" &&
			grep -q '"set_source": "built-in"' "$d/info1.json"; then
			pass "refused, exit 1, nothing uploaded: '$(cat "$d/r1.err")' / '$(cat "$d/r2.err")'"
		else
			fail "refusals: exit $rc1/$rc2: $(cat "$d/r1.out" "$d/r1.err" "$d/r2.out" "$d/r2.err"); info $(cat "$d/info0.json" "$d/info1.json")"
		fi
	fi

	# ---- 1. commission ----
	F commission --params "$BASE" --out "$d/fitted.ini" --json >"$d/comm.json" 2>"$d/comm.err"
	local rc=$?
	F info --json >"$d/info.json" 2>&1
	for i in 0 2; do
		"$FM" amplitude --params "$plant" --voltage "${op[$i]}" --freq "${op[$((i + 1))]}" --json >"$d/amp_plant$i.json"
		"$FM" amplitude --params "$d/fitted.ini" --voltage "${op[$i]}" --freq "${op[$((i + 1))]}" --json \
			>"$d/amp_fit$i.json" 2>&1
	done
	if [ "$rc" -eq 0 ] && $PY - "$d" "$name" <<'PY'; then
import json, re, sys
d, name = sys.argv[1], sys.argv[2]
c = json.load(open(d + "/comm.json"))
info = json.load(open(d + "/info.json"))
peak = json.load(open(d + "/modes.json"))["resonance_hz"]
keys = ["resonance_hz", "fitted_resonance_hz", "leaf_spring_stiffness_factor", "moment_per_volt_factor",
        "residual", "set_id", "set_crc"]
missing = [k for k in keys if k not in c]
assert not missing, missing
assert c["next"] == "calibrate-speed", c.get("next")  # what comes after commissioning
# the sweep's feeder time: SweepStart (host to node, id 0x028) to SweepResult (0x037) in the bus log
t0 = t1 = None
for line in open(d + "/can.log"):
    f = line.split()
    if len(f) < 3 or line.startswith("#"):
        continue
    if f[1] == "h>n" and f[2].startswith("028#"):
        t0 = float(f[0])
    elif f[1] == "n>h" and f[2].startswith("037#") and t0 is not None:
        t1 = float(f[0])
assert t0 is not None and t1 is not None, "no SweepStart/SweepResult in the bus log"
gains = []
for i in (0, 2):
    a = json.load(open("%s/amp_plant%d.json" % (d, i)))["tip_amplitude_um"]
    b = json.load(open("%s/amp_fit%d.json" % (d, i)))["tip_amplitude_um"]
    gains.append(100 * (b - a) / a)
e_meas = 100 * (c["resonance_hz"] - peak) / peak
e_fit = 100 * (c["fitted_resonance_hz"] - peak) / peak
print("  %s: plant FRF peak %.2f Hz; measured %.2f Hz (%+.3f %%), fitted %.3f Hz (%+.3f %%); gain at the drive "
      "frequencies %+.3f %%, %+.3f %%; stiffness %.4g (x%.4f), moment %.4g (x%.4f), residual %.2f %%; sweep %.2f s "
      "feeder time (%.2f s real), whole command %.2f s; set 0x%08X" %
      (name, peak, c["resonance_hz"], e_meas, c["fitted_resonance_hz"], e_fit, gains[0], gains[1],
       c["leaf_spring_stiffness_factor"], c["stiffness_ratio"], c["moment_per_volt_factor"], c["moment_ratio"],
       100 * c["residual"], t1 - t0, c["sweep_s"], c["total_s"], c["set_id"]))
ok = (abs(e_meas) <= 0.5 and abs(e_fit) <= 0.5 and all(abs(g) <= 2 for g in gains) and t1 - t0 <= 15
      and info["set_source"] == "stored" and info["set_id"] == c["set_id"] and info["set_crc"] == c["set_crc"]
      and abs(info["resonance_hz"] - c["fitted_resonance_hz"]) <= 0.01)
sys.exit(0 if ok else 1)
PY
		pass "commission: resonance and fit within 0.5 %, gains within 2 %, sweep within 15 s, the set running"
	else
		fail "commission exit $rc: $(cat "$d/comm.json" "$d/comm.err" | grep -v '^upload:'); info $(cat "$d/info.json")"
	fi

	# ---- 2. open loop with and without the accelerometer, each point from rest ----
	# the reads below are no keep-alive: no command timeout for this part
	# (the sweep kept its own)
	F set-param cmd_timeout_ms 0 >/dev/null || fail "set-param cmd_timeout_ms 0"
	local last=
	for sensor in 1 0; do
		for i in 0 2; do
			local v=${op[$i]} f=${op[$((i + 1))]}
			rest
			[ "$i" -eq 0 ] && { F set-param sensor_mode "$sensor" >/dev/null || fail "set-param sensor_mode $sensor"; }
			F set --voltage "$v" --freq "$f" >"$d/set.out" 2>&1 || fail "set $v V $f Hz: $(cat "$d/set.out")"
			F start >/dev/null 2>&1 || fail "start at $v V $f Hz"
			tl_feeder_wait "$log" 2 "$name"
			reads 4 "$d/st_${sensor}_$i.json"
			local sm=accel
			[ "$sensor" = 0 ] && sm=none
			"$HS" --params "$d/fitted.ini" --plant-params "$plant" --sensor $sm --noise 1 --voltage "$v" --freq "$f" \
				--seconds 3 --json >"$d/true_${sensor}_$i.json"
			last="$sensor $i"
		done
	done
	# the CAN run's own truth: the last second of the last point, still running
	tl_stop "$name"
	tail -1 "$T/$name.out" >"$d/hs.json"
	if $PY - "$d" "$name" "${op[*]}" "$last" <<'PY'; then
import json, sys
d, name, ops = sys.argv[1], sys.argv[2], [float(x) for x in sys.argv[3].split()]
ok = True
def mean(path, key):
    rows = [json.loads(l) for l in open(path) if l.strip()]
    assert len(rows) >= 3, path
    assert all(r["state"] == "running" for r in rows), rows
    return sum(r[key] for r in rows) / len(rows)
for sensor in (1, 0):
    for i in (0, 2):
        t = json.load(open("%s/true_%d_%d.json" % (d, sensor, i)))
        amp, spd = mean("%s/st_%d_%d.json" % (d, sensor, i), "amplitude_um"), mean("%s/st_%d_%d.json" % (d, sensor, i), "speed_mm_s")
        ea = 100 * (amp - t["true_amplitude_um"]) / t["true_amplitude_um"]
        es = spd - t["true_speed_mm_s"]
        good = abs(ea) <= 1 and (abs(es) <= 0.3 or abs(es) <= 0.05 * t["true_speed_mm_s"]) and t["true_speed_mm_s"] > 1
        ok &= good
        print("  %s: %s %3.0f V %3.0f Hz: amplitude %.3f um reported, %.3f true (%+.2f %%); speed %.3f mm/s reported, "
              "%.3f true (%+.2f %%)%s" % (name, "accelerometer" if sensor else "no sensor    ", ops[i], ops[i + 1],
              amp, t["true_amplitude_um"], ea, spd, t["true_speed_mm_s"], 100 * es / t["true_speed_mm_s"],
              "" if good else "  <- off"))
hs = json.load(open(d + "/hs.json"))
t = json.load(open(d + "/true_0_2.json"))
cross = abs(hs["true_speed_mm_s"] - t["true_speed_mm_s"]) <= 0.01 * t["true_speed_mm_s"] and \
        abs(hs["true_amplitude_um"] - t["true_amplitude_um"]) <= 0.01 * t["true_amplitude_um"]
print("  %s: the CAN run's own truth at its last point: %.3f mm/s, %.3f um (virtual-time run: %.3f, %.3f)" %
      (name, hs["true_speed_mm_s"], hs["true_amplitude_um"], t["true_speed_mm_s"], t["true_amplitude_um"]))
sys.exit(0 if ok and cross else 1)
PY
		pass "open loop after commissioning: amplitude within 1 %, speed within 5 % (or 0.3 mm/s), with and without the accelerometer"
	else
		fail "open loop after commissioning"
	fi
	return "$fails"
}

pids=()
for n in "${PLANTS[@]}"; do
	one_plant "$n" >"$T/$n.log" 2>&1 &
	pids+=($!)
done
for k in "${!PLANTS[@]}"; do
	wait "${pids[$k]}" && pass=$((pass + 1)) || fail=$((fail + 1))
	cat "$T/${PLANTS[$k]}.log"
done
tl_name="commission e2e (${PLANTS[*]})"
tl_end
