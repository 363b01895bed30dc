#!/bin/sh
# feeder-model's command line: bad input is refused with one line on stderr,
# exit status 2 and nothing on stdout; --json output carries the fixed keys.
set -u
B=${FEEDER_MODEL:-build/host/feeder-model}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
. "$(dirname "$0")/lib.sh"

# has_keys JSON KEY...: the object parses and has every key
has_keys() {
    json=$1; shift
    if printf '%s' "$json" | python3 -c '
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
n=$("$B" modes --modes 5 --json | python3 -c 'import json,sys; print(len(json.load(sys.stdin)["modes_hz"]))')
[ "$n" = 5 ] && ok || bad "modes --modes 5 gave $n"

# frf --csv: header plus N rows
rows=$("$B" frf --from 50 --to 400 --points 7 --csv | wc -l)
[ "$rows" = 8 ] && ok || bad "frf --csv rows $rows"

# calibrate writes a loadable file reproducing the shipped set
"$B" calibrate --params model/params/chao2007-table1.ini --resonance-hz 330 --speed-point 150,250,6.85 \
    --out "$T/cal.ini" --json >"$T/cal.json" && ok || bad "calibrate failed"
has_keys "$(cat "$T/cal.json")" leaf_spring_stiffness_factor moment_per_volt_factor
v=$("$B" speed --voltage 150 --freq 250 --params "$T/cal.ini" --json |
    python3 -c 'import json,sys; print(round(json.load(sys.stdin)["speed_mm_s"], 6))')
[ "$v" = 6.85 ] && ok || bad "calibrated speed $v"

# codegen --blob (coefficient sets, issue 9): the file, the id, refusals
refused codegen
refused codegen --blob "$T/s.bin" --set-id -1
refused codegen --blob "$T/s.bin" --set-id 0x100000000
refused codegen --blob "$T/s.bin" --set-id 12abc
refused codegen --out "$T/h.h" --set-id 5
refused codegen --blob "$T/s.bin" --tick-hz 10000
[ ! -e "$T/s.bin" ] && ok || bad "a refused codegen --blob left a file"
"$B" codegen --blob "$T/s.bin" --set-id 0xC0FFEE --json >"$T/cg.json" && ok || bad "codegen --blob failed"
has_keys "$(cat "$T/cg.json")" set_id set_crc blob resonance_hz tick_hz
id=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["set_id"])' "$T/cg.json")
[ "$id" = 12648430 ] && ok || bad "codegen --set-id 0xC0FFEE gave id $id"
size=$(wc -c <"$T/s.bin")
[ "$size" = 8452 ] && ok || bad "blob of $size bytes"
magic=$(head -c 4 "$T/s.bin")
[ "$magic" = FCS1 ] && ok || bad "blob magic '$magic'"

echo "feeder-model CLI: $pass passed, $fail failed"
[ $fail -eq 0 ]
