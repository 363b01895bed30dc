#!/bin/sh
# host-sim's command line: bad input (flags, values, files, a command the
# firmware refuses) gets one line on stderr, exit status 2 and nothing on
# stdout; --json carries the fixed keys with sane values; --trace writes
# its columns; --realtime keeps to the wall clock.
set -u
B=${HOST_SIM:-build/host/host-sim}
. "$(dirname "$0")/../lib/lib.sh"

printf '[beam]\nlength_mm = -3\n' >"$T/broken.ini"
printf '0 set 150 250\n0 warp 9\n' >"$T/bad.scn"
refused
refused --bogus
refused --voltage 150 --freq 250
refused --voltage 150 --seconds 1
refused --voltage x --freq 250 --seconds 1
refused --voltage -1 --freq 250 --seconds 1
refused --voltage 150 --freq 0 --seconds 1
refused --voltage 150 --freq 250 --seconds 0
refused --voltage 150 --freq 250 --seconds 1 --sensor maybe
refused --voltage 150 --freq 250 --seconds 1 --tick-hz 10000
refused --voltage 150 --freq 250 --seconds 1 --tick-hz 40500
refused --voltage 150 --freq 250 --seconds 1 --noise -1
refused --voltage 150 --freq 250 --seconds 1 --params /nonexistent.ini
refused --voltage 150 --freq 250 --seconds 1 --params "$T/broken.ini"
refused --voltage 150 --freq 250 --seconds 1 --plant-params "$T/broken.ini"
refused --voltage 150 --freq 250 --seconds 1 --trace /nonexistent/dir/t.csv
refused --scenario "$T/bad.scn"
refused --scenario /nonexistent.scn
refused --scenario tests/scenarios/faults.scn --voltage 150
refused --node 3 --voltage 150 --freq 250 --seconds 1
# well-formed, but the firmware refuses the command: said, not run
refused --voltage 300 --freq 250 --seconds 1
refused --voltage 150 --freq 59 --seconds 1
refused --voltage 150 --freq 320 --seconds 1
grep -q "refused SetDrive: out-of-range" "$T/err" && ok || bad "the refusal names the reason: $(cat "$T/err")"

# --json: the documented keys, and values that make sense
if "$B" --voltage 150 --freq 250 --seconds 1.5 --sensor none --json >"$T/run.json" 2>"$T/err"; then
    if /usr/bin/python3 - "$T/run.json" <<'PY'; then ok; else bad "json: $(cat "$T/run.json")"; fi
import json, sys
o = json.load(open(sys.argv[1]))
keys = ["ticks", "tick_hz", "seconds", "voltage_v", "freq_hz", "state", "faults", "true_amplitude_um",
        "observer_amplitude_um", "true_speed_mm_s", "estimated_speed_mm_s", "true_distance_mm", "ns_per_tick"]
missing = [k for k in keys if k not in o]
assert not missing, missing
assert o["ticks"] == 60000 and o["tick_hz"] == 40000 and abs(o["seconds"] - 1.5) < 1e-9
assert o["state"] == "running" and o["voltage_v"] == 150 and o["freq_hz"] == 250
assert abs(o["observer_amplitude_um"] / o["true_amplitude_um"] - 1) < 0.005
assert abs(o["estimated_speed_mm_s"] - o["true_speed_mm_s"]) < 0.05 * o["true_speed_mm_s"]
assert o["ns_per_tick"] > 0
PY
else bad "json run failed: $(cat "$T/err")"; fi

# --trace: a header and one row per --trace-every ticks
if "$B" --voltage 150 --freq 250 --seconds 0.1 --trace "$T/t.csv" --trace-every 40 >/dev/null 2>&1; then
    rows=$(($(wc -l <"$T/t.csv") - 1))
    cols=$(head -1 "$T/t.csv" | tr ',' '\n' | wc -l)
    [ "$rows" -eq 100 ] && [ "$cols" -eq 18 ] && ok || bad "trace: $rows rows, $cols columns"
else bad "trace run failed"; fi

# --realtime: 0.5 simulated seconds take at least 0.5 s of wall time (it
# never runs ahead of the wall clock). How little more it takes is a figure
# for an idle machine (make bench); here only a bound a loaded machine keeps:
# it ends (0.5 s of simulation is 0.1 s of CPU at full speed).
t0=$(date +%s.%N)
"$B" --voltage 150 --freq 250 --seconds 0.5 --realtime >/dev/null 2>&1 || bad "realtime run failed"
t1=$(date +%s.%N)
if awk -v a="$t0" -v b="$t1" 'BEGIN { d = b - a; exit !(d >= 0.5 && d < 60) }'; then ok; else
    bad "realtime: 0.5 s simulated took $(awk -v a="$t0" -v b="$t1" 'BEGIN { print b - a }') s"; fi

# --help (and -h): exit 0, on stdout, nothing on stderr, and it names every
# option the parser accepts (the option table in host-sim/main.c)
for h in --help -h; do
    "$B" $h >"$T/help" 2>"$T/err"
    rc=$?
    [ $rc -eq 0 ] && [ -s "$T/help" ] && [ ! -s "$T/err" ] && ok || bad "$h: rc $rc, stdout $(wc -c <"$T/help") bytes, stderr '$(cat "$T/err")'"
done
"$B" --voltage 150 --help >"$T/help2" 2>&1 && cmp -s "$T/help" "$T/help2" && ok || bad "--help after other options"
optnames=$(sed -n '/arg_opt opts\[\] = {/,/};/p' host-sim/main.c | grep -o '{"[a-z-]*", [01]' | sed 's/{"\([a-z-]*\)".*/\1/')
nopts=$(echo "$optnames" | wc -w)
[ "$nopts" -ge 20 ] && ok || bad "found only $nopts options in host-sim/main.c's table"
for o in $optnames; do
    grep -q -- "--$o\b" "$T/help" && ok || bad "--help does not list --$o"
done
# and nothing it lists is unknown to the parser
for o in $(grep -o -- '--[a-z][a-z-]*' "$T/help" | sort -u); do
    case " help $(echo $optnames) " in *" ${o#--} "*) ok ;; *) bad "--help lists $o, which the parser does not know" ;; esac
done
# --can with --json: the object at the end of the real-time run, alone on stdout (the banner on stderr)
"$B" --can slcan-tcp:127.0.0.1:0 --seconds 0.3 --json >"$T/canjson" 2>"$T/err"
if /usr/bin/python3 -c 'import json,sys; o=json.load(open(sys.argv[1])); sys.exit(0 if o["state"] == "idle" and "true_speed_mm_s" in o and "resonance_hz" in o else 1)' "$T/canjson"; then ok; else
    bad "--can --json: $(cat "$T/canjson" "$T/err")"; fi

tl_end
