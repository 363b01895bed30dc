#!/bin/bash
# test_feederctl.sh - host-sim on slcan-tcp, driven by feederctl, end to end:
#   1. bad arguments: exit 2, one line on stderr, nothing sent (checked
#      against a port where nothing listens: a connect would exit 4);
#   2. status; set 150 V / 250 Hz; start; status until the estimated speed
#      settles (near 6.8 mm/s); rejections with their reasons (exit 1);
#      parameters; scan; monitor (CSV and text); stop;
#   3. the command timeout (cmd-timeout in the faults) and clear-faults;
#      start's note on how to keep the drive alive; monitor --keep-alive
#      keeps it running past the timeout, plain monitor does not;
#   4. no node (exit 3), no transport (exit 4), another node id (--node),
#      host-sim on slcan-pty with feederctl on slcan-pty:PATH;
#   5. malformed SLCAN from a raw TCP client: BEL answers, host-sim keeps
#      time and keeps serving.
# Every wait is for something to happen (tests/lib/lib.sh), and a duration
# that matters to the firmware is feeder time, read from host-sim's
# --can-log: on a loaded machine host-sim's real time runs slow (it slips
# rather than race), so 1.5 s of wall time can be less than the 1 s command
# timeout for it. The Status period is checked in feeder time on the bus,
# the monitors by the lines they print.
# Usage: tests/e2e/test_feederctl.sh. Needs build/host/host-sim and
# build/host/feederctl. Prints PASS/FAIL lines; exits 0 if all pass.
. "$(dirname "$0")/../lib/lib.sh"
for b in "$HS" "$FC"; do
	[ -x "$b" ] || { echo "FAIL: $b not built (make $b)"; exit 1; }
done
tmp=$T

# monitor_until OUT ERR COND [ARGS...]: feederctl monitor ARGS in the
# background until the shell condition COND holds, then SIGINT; its exit
# status in rc (the monitor's output is checked, not how long it ran)
monitor_until() {
	local out=$1 err=$2 cond=$3
	shift 3
	: >"$out"
	"$FC" "${C[@]}" monitor "$@" >"$out" 2>"$err" &
	local mp=$!
	tl_until "! kill -0 $mp 2>/dev/null || { $cond; }"
	kill -INT "$mp" 2>/dev/null
	wait "$mp"
	rc=$?
}
# the mean feeder-time period (ms) of the last N frames with id ID (hex,
# the node's) in the bus log
period_ms() {
	awk -v id="$1#" '$2 == "n>h" && index($3, id) == 1 { t[n++] = $1 } END {
		if (n < '"$2"' + 1) { print "none"; exit }
		printf "%.2f\n", 1000 * (t[n - 1] - t[n - 1 - '"$2"']) / '"$2"' }' "$LOG"
}

# run WANT_RC feederctl-args...: runs feederctl, output in $tmp/out, $tmp/err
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

# ---- 1. bad arguments, before any host-sim ---------------------------------
# a free port: nothing listens there, so a connect attempt would give 4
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
done <<EOF

--can $NOHOST
status
--can foo status
--can slcan-tcp:127.0.0.1 status
--can slcan-tcp:127.0.0.1:99999 status
--can socketcan: status
--can $NOHOST frobnicate
--can $NOHOST set --voltage 150
--can $NOHOST set --freq 250
--can $NOHOST set --voltage -1 --freq 250
--can $NOHOST set --voltage abc --freq 250
--can $NOHOST set --voltage 150 --freq 0
--can $NOHOST set --voltage 150 --freq 700
--can $NOHOST set --voltage 150 --freq 250 --ramp-ms 70000
--can $NOHOST set --voltage 150 --freq 250 --ramp-ms 1.5
--can $NOHOST set --voltage 150 --voltage 150 --freq 250
--can $NOHOST start now
--can $NOHOST --ramp-ms 5 start
--can $NOHOST --node 64 status
--can $NOHOST --node x status
--can $NOHOST --node 0 status
--can $NOHOST --node 0 monitor
--can $NOHOST --node 0 get vmax_dV
--can $NOHOST --timeout-ms 0 status
--can $NOHOST --bitrate 300000 status
--can $NOHOST get
--can $NOHOST get nope
--can $NOHOST get 99
--can $NOHOST set-param vmax_dV
--can $NOHOST set-param vmax_dV 99999
--can $NOHOST set-param vmax_dV 1.5
--can $NOHOST set-param node_id 0
--can $NOHOST status --csv
--can $NOHOST monitor --csv --csv
--can $NOHOST monitor --keep-alive --keep-alive
--can $NOHOST status --keep-alive
--can $NOHOST --wat status
--can $NOHOST set-speed --freq 250
--can $NOHOST set-speed --mm-s 10
--can $NOHOST set-speed --mm-s 0 --freq 250
--can $NOHOST set-speed --mm-s -3 --freq 250
--can $NOHOST set-speed --mm-s 10 --freq 250 --um 5
--can $NOHOST set-speed --mm-s 10 --freq 250 --ramp-ms 70000
--can $NOHOST set-amplitude --um 20
--can $NOHOST set-amplitude --um 700 --freq 250
--can $NOHOST set-amplitude --mm-s 10 --freq 250
--can $NOHOST set --voltage 150 --freq 250 --mm-s 3
--can $NOHOST status --mm-s 3
EOF
[ "$bad" -eq 0 ] && pass "bad arguments: exit 2, one line on stderr, nothing sent"
run 0 --help && grep -q "^usage: feederctl" "$tmp/out" && pass "--help"
run 4 --can "$NOHOST" status && grep -q "feederctl: slcan-tcp: connect" "$tmp/err" && pass "no transport: exit 4 ($(cat "$tmp/err"))"

# ---- host-sim ---------------------------------------------------------------
# (its --can-log is the feeder's clock: the waits below are feeder time)
# (--seconds: a cap far above the test's length on any machine; it is
# stopped at the end)
tl_host_sim hs --seconds 3600 --can-log "$tmp/can.log" || exit 1
LOG=$tmp/can.log
C=(--can "$CAN")
PORT1=$PORT
# The session's checks (2.) are not about the command timeout: it is off
# until 3. tests it. A loaded machine can leave more than its 1 s between
# two feederctl commands, and the drive would stop under the checks.
run 0 "${C[@]}" get cmd_timeout_ms && grep -q "^node 1: cmd_timeout_ms = 1000 " "$tmp/out" &&
	pass "cmd_timeout_ms 1000 by default: $(cat "$tmp/out")"
run 0 "${C[@]}" set-param cmd_timeout_ms 0

# ---- 2. a session -------------------------------------------------------------
run 0 "${C[@]}" status && grep -q "^node 1: idle, faults none, notices config-reset, last reject none; 0.0 V" "$tmp/out" &&
	pass "status: $(cat "$tmp/out")"
run 0 "${C[@]}" diag && grep -q "^node 1: reset cause: power-on (fault exception 255 none" "$tmp/out" &&
	grep -q "^node 1: tick: 0 overruns, worst 0 ns (not measured on this board); clock source fixed$" "$tmp/out" &&
	grep -q "^node 1: CAN: error-active, TEC 0, REC 0, 0 bus-off events$" "$tmp/out" &&
	grep -q "^node 1: uptime [0-9]* s; tick running, watchdog ok, main loop ok, CAN started$" "$tmp/out" &&
	pass "diag: $(tr '\n' '|' <"$tmp/out")"
run 0 "${C[@]}" diag --json && $PY - "$tmp/out" <<'PY' && pass "diag --json: $(cat "$tmp/out")"
import json, sys
d = json.load(open(sys.argv[1]))
sys.exit(0 if d["reset_cause"] == "power-on" and d["clock_source"] == "fixed" and d["tick_running"]
         and d["watchdog_ok"] and not d["main_loop_stalled"] and d["can_state"] == "error-active" else 1)
PY
run 2 "${C[@]}" start --json && pass "--json belongs to diag and status: $(cat "$tmp/err")"
run 1 "${C[@]}" start && grep -q "^node 1: start: rejected: no-setpoint$" "$tmp/out" && pass "start before set: rejected (no-setpoint), exit 1"
run 0 "${C[@]}" set --voltage 150 --freq 250 && grep -q "^node 1: set 150.0 V 250.00 Hz ramp 0 ms: accepted$" "$tmp/out" &&
	pass "set --voltage 150 --freq 250: accepted"
run 0 "${C[@]}" start && grep -q "^node 1: start: accepted$" "$tmp/out" && pass "start: accepted"
settled=""
prev=""
stable=0
for i in $(seq 40); do
	tl_feeder_wait "$LOG" 0.2 hs || break
	run 0 "${C[@]}" status || break
	line=$(cat "$tmp/out")
	speed=$(sed -n 's/.*speed \(-\{0,1\}[0-9.]*\) mm\/s$/\1/p' "$tmp/out")
	case $line in *": running,"*) ;; *) prev=""; stable=0; continue ;; esac
	if [ -n "$prev" ] && $PY -c "import sys; sys.exit(0 if abs($speed - $prev) <= 0.05 else 1)"; then
		stable=$((stable + 1))
	else
		stable=0
	fi
	prev=$speed
	if [ "$stable" -ge 3 ]; then
		settled=$speed
		break
	fi
done
if [ -n "$settled" ] && $PY -c "import sys; sys.exit(0 if 6.2 <= $settled <= 7.5 else 1)"; then
	pass "the estimated speed settles at $settled mm/s (4 readings within 0.05 mm/s; model: 6.85): $line"
else
	fail "the speed did not settle near 6.8 mm/s (last: $line)"
fi
run 1 "${C[@]}" set --voltage 400 --freq 250 && grep -q "rejected: out-of-range: 400.0 V is above vmax_dV 250.0 V$" "$tmp/out" && pass "set 400 V: $(cat "$tmp/out")"
run 1 "${C[@]}" set --voltage 150 --freq 320 && grep -q "rejected: out-of-range: 320.00 Hz is above fmax_cHz 310.00 Hz$" "$tmp/out" && pass "set 320 Hz: $(cat "$tmp/out")"
run 1 "${C[@]}" set-param fmin_cHz 40000 && grep -q "rejected: out-of-range: fmin_cHz 40000 is not below fmax_cHz 31000$" "$tmp/out" && pass "set-param fmin_cHz 40000 (above f_max): $(cat "$tmp/out")"
run 1 "${C[@]}" set-param fmax_cHz 20000 && grep -q "rejected: wrong-state$" "$tmp/out" && pass "set-param fmax_cHz below the running setpoint: $(cat "$tmp/out")"
run 1 "${C[@]}" save && grep -q "^node 1: save: rejected: wrong-state$" "$tmp/out" && pass "save while running: $(cat "$tmp/out")"
run 0 "${C[@]}" status && grep -q "running, faults none, notices config-reset, last reject wrong-state" "$tmp/out" && pass "the Heartbeat's last reject: $(cat "$tmp/out")"
run 0 "${C[@]}" get vmax_dV && grep -q "^node 1: vmax_dV = 2500 (0.1 V)$" "$tmp/out" && pass "get vmax_dV: $(cat "$tmp/out")"
run 0 "${C[@]}" get 4 && grep -q "^node 1: cmd_timeout_ms = 0 " "$tmp/out" && pass "get 4: $(cat "$tmp/out")"
# the gates' report (FeedRateStatus) once their distance is set; no part has passed
run 0 "${C[@]}" set-param gate_dist_dmm 600 && run 0 "${C[@]}" status
grep -qx "node 1: gates 0.00 parts/min, gate speed none, correction 1.0000" "$tmp/out" && pass "status with the gates: $(sed -n 3p "$tmp/out")" ||
	fail "status with the gates: $(cat "$tmp/out")"
run 0 "${C[@]}" status --json
grep -q '"parts_per_min": 0.00' "$tmp/out" && grep -q '"gate_speed_mm_s": null' "$tmp/out" &&
	pass "status --json with the gates: parts_per_min, gate_speed_mm_s" || fail "status --json with the gates: $(cat "$tmp/out")"
# (host-sim without --track: no gate input present, the pitch unknown)
if run 1 "${C[@]}" set-rate --per-min 20 --freq 250 && grep -q "rejected: wrong-state" "$tmp/out"; then
	pass "set-rate without a track-end gate: $(cat "$tmp/out")"
else
	fail "set-rate without a track-end gate: $(cat "$tmp/out")"
fi
run 0 "${C[@]}" set-param gate_dist_dmm 0 && run 0 "${C[@]}" status
! grep -q "gates" "$tmp/out" && pass "no gates: no gate line" || fail "no gates, still a gate line: $(cat "$tmp/out")"
run 0 "${C[@]}" set-param status_ms 10 && grep -q "^node 1: status_ms = 10 " "$tmp/out" && pass "set-param status_ms 10: $(cat "$tmp/out")"
run 0 "${C[@]}" --timeout-ms 3000 scan && grep -q "^node 1: running, faults none, notices config-reset, serial 4853494d0000000000000001$" "$tmp/out" && [ "$(wc -l <"$tmp/out")" -eq 1 ] &&
	pass "scan: $(cat "$tmp/out")"
run 0 "${C[@]}" status # keep-alive: the monitor only listens
# 40 rows (0.4 s of Status frames: within the 1 s command timeout)
monitor_until "$tmp/csv" "$tmp/err" '[ "$(wc -l <"$tmp/csv")" -ge 41 ]' --csv
rows=$(($(wc -l <"$tmp/csv") - 1))
period=$(period_ms 033 40)
if [ "$rc" -eq 0 ] && head -1 "$tmp/csv" | grep -qx "t_s,node,state,faults,last_reject,voltage_V,freq_Hz,amplitude_um,speed_mm_s" &&
	[ "$rows" -ge 40 ] && $PY - "$tmp/csv" <<'PY'; then
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
ok = all(r["state"] == "running" and r["voltage_V"] == "150.0" and r["freq_Hz"] == "250.00"
         and 6.0 < float(r["speed_mm_s"]) < 8.0 for r in rows)
sys.exit(0 if ok else 1)
PY
	pass "monitor --csv: $rows rows, exit 0 on SIGINT; e.g. $(sed -n 3p "$tmp/csv")"
else
	fail "monitor --csv: exit $rc, $rows rows: $(head -3 "$tmp/csv") $(cat "$tmp/err")"
fi
# status_ms 10 in feeder time, on the bus (host-sim's log)
awk -v p="$period" 'BEGIN { exit !(p >= 9.9 && p <= 10.1) }' && pass "Status every $period ms of feeder time after status_ms 10 (the last 40 on the bus)" ||
	fail "Status period after status_ms 10: $period ms of feeder time"
run 0 "${C[@]}" status # keep-alive
run 0 "${C[@]}" set-param status_ms 20
monitor_until "$tmp/mon" "$tmp/err" '[ "$(grep -c " s  running, faults none, notices config-reset" "$tmp/mon")" -ge 3 ]'
if [ "$rc" -eq 0 ] && [ "$(grep -c " s  running, faults none, notices config-reset" "$tmp/mon")" -ge 3 ]; then
	pass "monitor: $(wc -l <"$tmp/mon") lines (one per Heartbeat), e.g. '$(sed -n 2p "$tmp/mon")'"
else
	fail "monitor: exit $rc: $(cat "$tmp/mon" "$tmp/err")"
fi
run 0 "${C[@]}" stop && grep -q "^node 1: stop: accepted$" "$tmp/out" && pass "stop: accepted"
idle=""
tl_until 'run 0 "${C[@]}" status && grep -q "^node 1: idle," "$tmp/out"' hs && idle=1
[ -n "$idle" ] && pass "after stop: $(cat "$tmp/out")" || fail "not idle after stop: $(cat "$tmp/out")"

# ---- 2b. device information and coefficient sets -------------------------
FM=build/host/feeder-model
run 0 "${C[@]}" info && grep -q "^node 1: firmware 0.0.0-dev on host-sim, tick 40000 Hz$" "$tmp/out" &&
	grep -q "^node 1: coefficient set: built-in, id 0x[0-9A-F]\{8\}, CRC 0x[0-9A-F]\{8\}, resonance 330.00 Hz; stored set: none$" "$tmp/out" &&
	pass "info: $(tr '\n' ' ' <"$tmp/out")"
run 0 "${C[@]}" info --json && $PY -c 'import json, sys; d = json.load(open(sys.argv[1])); assert d["tick_hz"] == 40000 and d["set_source"] == "built-in" and abs(d["resonance_hz"] - 330) < 0.01 and d["stored_set"] == "none", d' "$tmp/out" &&
	pass "info --json: $(cat "$tmp/out")"
run 1 "${C[@]}" use-stored-coeffs && grep -q "rejected: bad-data" "$tmp/out" && pass "use-stored-coeffs, nothing stored: $(cat "$tmp/out")"
run 0 "${C[@]}" use-builtin-coeffs && grep -q "accepted" "$tmp/out" && pass "use-builtin-coeffs: $(cat "$tmp/out")"
head -c 100 /dev/zero >"$tmp/short.bin"
run 2 "${C[@]}" upload-coeffs "$tmp/short.bin" && grep -q "not a coefficient set" "$tmp/err" && pass "upload-coeffs, a short file: $(cat "$tmp/err")"
if [ -x "$FM" ] && "$FM" codegen --params model/params/chao2007.ini --tick-hz 20000 --blob "$tmp/s20k.bin" >/dev/null; then
	run 1 "${C[@]}" upload-coeffs "$tmp/s20k.bin" && grep -q "for a 20000 Hz tick, the node runs at 40000 Hz" "$tmp/out" &&
		pass "upload-coeffs, another tick rate: $(cat "$tmp/out")"
	cp "$tmp/s20k.bin" "$tmp/bad.bin" && printf '\x01' | dd of="$tmp/bad.bin" bs=1 seek=4000 conv=notrunc 2>/dev/null
	run 2 "${C[@]}" upload-coeffs "$tmp/bad.bin" && grep -q "damaged" "$tmp/err" && pass "upload-coeffs, a damaged file: $(cat "$tmp/err")"
else
	fail "feeder-model codegen --blob failed (make $FM)"
fi

# ---- 3. the command timeout -----------------------------------------------------
# Started and left alone, the drive stops by itself: when, is read from the
# bus log (feeder time from the last frame the node took to the state
# change), so no wait of this script's decides it.
run 0 "${C[@]}" set-param cmd_timeout_ms 1000
mark=$(($(wc -l <"$LOG") + 1))
run 0 "${C[@]}" start
tl_until 'tail -n +$mark "$LOG" | grep -q "^# [0-9.]* state stopping"' hs
# (the last keep-alive: an Enable, SetDrive, HeartbeatRequest, SetSpeed or
# SetAmplitude, protocol.c's keep_alive; a GetParam or InfoRequest the host
# sends after it, e.g. on a loaded machine, restarts nothing)
after=$(tail -n +"$mark" "$LOG" | awk 'function hex(h, i, v) { v = 0; for (i = 1; i <= length(h); i++) v = v * 16 + index("0123456789ABCDEF", substr(h, i, 1)) - 1; return v }
	$2 == "h>n" && !stop { c = hex(substr($3, 1, index($3, "#") - 1)) % 32; if (c == 1 || c == 2 || c == 3 || c == 12 || c == 13) cmd = $1 }
	$1 == "#" && $3 == "state" && $4 == "running" { run = $2 }
	$1 == "#" && $3 == "state" && $4 == "stopping" && !stop { stop = $2 } END { if (run && stop) printf "%.4f", stop - cmd }')
# (within 10 ms: the log's frame times are their last bits on the modelled
# bus, the state the bridge's at its steps, the timeout counted by the 1 ms
# schedule)
if [ -n "$after" ] && awk -v d="$after" 'BEGIN { exit !(d >= 0.99 && d <= 1.01) }'; then
	pass "command timeout: running, then stopping $after s of feeder time after the last command (cmd_timeout_ms 1000)"
else
	fail "command timeout: no stop 1 s after the last command in the bus log ('$after' s): $(tail -n +"$mark" "$LOG" | grep '^#')"
fi
run 0 "${C[@]}" status
if grep -q "^node 1: \(stopping\|idle\), faults cmd-timeout, notices config-reset" "$tmp/out"; then
	pass "command timeout: cmd-timeout in the faults: $(cat "$tmp/out")"
else
	fail "no cmd-timeout fault: $(cat "$tmp/out")"
fi
run 0 "${C[@]}" clear-faults && grep -q "^node 1: clear-faults: accepted$" "$tmp/out" && pass "clear-faults: accepted"
run 0 "${C[@]}" status && grep -q ", faults none, last reject none;" "$tmp/out" && pass "after clear-faults: $(cat "$tmp/out")"
# ---- 3b. keep-alive: start says how; monitor --keep-alive keeps the drive
# running past the timeout (2.6 s of feeder time, the timeout 1 s); plain
# monitor does not (it sees the drive stop)
run 0 "${C[@]}" start && grep -q "cmd_timeout_ms (1000 ms) without a command: keep it alive with 'feederctl ... monitor --keep-alive', or set 'cmd_timeout_ms 0'" "$tmp/err" &&
	[ "$(cat "$tmp/out")" = "node 1: start: accepted" ] && pass "start says how the drive stays alive: $(cat "$tmp/err")" ||
	fail "start: no keep-alive note: $(cat "$tmp/out" "$tmp/err")"
monitor_until "$tmp/mon" "$tmp/err" 'grep -q " s  \(stopping\|idle\), faults cmd-timeout" "$tmp/mon"'
if grep -q " s  \(stopping\|idle\), faults cmd-timeout" "$tmp/mon"; then
	pass "monitor without --keep-alive: the drive stops (cmd-timeout): '$(grep -m1 "cmd-timeout" "$tmp/mon")'"
else
	fail "monitor without --keep-alive: no cmd-timeout: $(tail -3 "$tmp/mon")"
fi
run 0 "${C[@]}" clear-faults
run 0 "${C[@]}" start
"$FC" "${C[@]}" monitor --keep-alive >"$tmp/mon" 2>"$tmp/err" &
mp=$!
tl_feeder_wait "$LOG" 2.6 hs
kill -INT "$mp"
wait "$mp"
rc=$?
last=$(tail -1 "$tmp/mon")
if [ "$rc" -eq 0 ] && grep -q "keep-alive: a HeartbeatRequest every 250 ms (cmd_timeout_ms 1000)" "$tmp/err" &&
	! grep -q "cmd-timeout\|stopping\|idle" "$tmp/mon" && $PY - "$last" <<'PY'; then
import sys
t, rest = sys.argv[1].split(" s  ", 1)
sys.exit(0 if float(t) >= 2.3 and rest.startswith("running, faults none") else 1)
PY
	pass "monitor --keep-alive: running for 2.6 s of feeder time past the 1 s timeout ($(wc -l <"$tmp/mon") Heartbeats, last '$last'); $(cat "$tmp/err")"
else
	fail "monitor --keep-alive: exit $rc, last '$last', $(grep -c "cmd-timeout" "$tmp/mon") cmd-timeout lines, stderr $(cat "$tmp/err")"
fi
run 0 "${C[@]}" status && grep -q "^node 1: running, faults none" "$tmp/out" && pass "still running after the keep-alive: $(cat "$tmp/out")" ||
	fail "not running after the keep-alive: $(cat "$tmp/out")"
run 0 "${C[@]}" set-param cmd_timeout_ms 0
run 0 "${C[@]}" start && [ ! -s "$tmp/err" ] && pass "start with cmd_timeout_ms 0: no note" || fail "start with cmd_timeout_ms 0: $(cat "$tmp/err")"
run 0 "${C[@]}" set-param cmd_timeout_ms 1000
run 0 "${C[@]}" stop
tl_until 'run 0 "${C[@]}" status && grep -q "^node 1: idle," "$tmp/out"' hs || fail "not idle after stop: $(cat "$tmp/out")"
run 0 "${C[@]}" --node 0 set --voltage 120 --freq 240 && grep -q "^node 1: set 120.0 V 240.00 Hz ramp 0 ms: accepted$" "$tmp/out" &&
	pass "broadcast (--node 0) set: $(cat "$tmp/out")"

# ---- 4. no node, another node -------------------------------------------------------
run 3 "${C[@]}" --node 5 status && grep -q "no answer from node 5 within 1000 ms" "$tmp/err" && pass "no node 5: exit 3 ($(cat "$tmp/err"))"
run 3 "${C[@]}" --node 5 --timeout-ms 200 start && pass "no node 5, start: exit 3"
tl_host_sim hs5 --seconds 3600 --node 5 || exit 1
C5=(--can "$CAN")
grep -q "node 5, 500000 bit/s" "$tmp/hs5.out" || fail "host-sim --node 5: $(cat "$tmp/hs5.out")"
run 0 "${C5[@]}" --node 5 status && grep -q "^node 5: idle" "$tmp/out" && pass "host-sim --node 5: $(cat "$tmp/out")"
run 3 "${C5[@]}" status && pass "node 1 on host-sim --node 5: no answer (exit 3)"
run 0 "${C5[@]}" scan && grep -qx "node 5: idle, faults none, notices config-reset, serial 4853494d0000000000000001" "$tmp/out" && pass "scan: $(cat "$tmp/out")"
tl_stop hs5

# ---- slcan-pty ----------------------------------------------------------------------
# (--port-file: the pty's path once host-sim serves it)
tl_spawn pty "$HS" --can slcan-pty --seconds 3600 --port-file "$tmp/pty.path"
PTY=
tl_wait_file "$tmp/pty.path" pty && PTY=$(cat "$tmp/pty.path")
if [ -n "$PTY" ] && run 0 --can "slcan-pty:$PTY" set --voltage 100 --freq 200 &&
	run 0 --can "slcan-pty:$PTY" status && grep -q "^node 1: idle, faults none, notices config-reset" "$tmp/out"; then
	pass "host-sim --can slcan-pty ($PTY), feederctl --can slcan-pty:$PTY: $(cat "$tmp/out")"
else
	fail "slcan-pty: $(cat "$tmp/pty.out" "$tmp/out" "$tmp/err" 2>/dev/null)"
fi
tl_stop pty

# ---- 5. malformed SLCAN ----------------------------------------------------------------
C=(--can "slcan-tcp:127.0.0.1:$PORT1")
if $PY - "$PORT1" <<'PY'; then
import os, socket, sys, time
s = socket.create_connection(("127.0.0.1", int(sys.argv[1])), timeout=60)  # (a budget: a loaded machine)
def ask(data, want):
    s.sendall(data)
    got = b""
    while len(got) < len(want):
        got += s.recv(len(want) - len(got))
    assert got == want, (data, got, want)
ask(b"V\r", b"V1001\r")
for bad in (b"xyz\r", b"t12\r", b"t1238\r", b"S9\r", b"t12311\r", b"T\r", b"\x01\xff\r", b"O1\r", b"t9995AA\r",
            b"r12Z\r", b"Z\r"):
    ask(bad, b"\a")
ask(b"A" * 5000 + b"\r", b"\a")          # an over-long line: one BEL
# 200 kB of random bytes without a CR (the channel closed, so nothing comes
# back meanwhile), then a CR: one BEL, and the server is in step again
s.sendall(os.urandom(200000).replace(b"\r", b"x"))
ask(b"\r", b"\a")
ask(b"V\r", b"V1001\r")
# open: the simulated feeder's frames arrive (a Heartbeat every 0.1 s of feeder time)
ask(b"O\r", b"\r")
buf, t0 = b"", time.time()
while b"t0305" not in buf and time.time() - t0 < 60:
    buf += s.recv(4096)
assert b"t0305" in buf, buf[:200]
s.close()
PY
	pass "malformed SLCAN answered with BEL (11 kinds, an over-long line, 200 kB of noise), frames flow after"
else
	fail "malformed SLCAN"
fi
run 0 "${C[@]}" status && pass "host-sim still serves: $(cat "$tmp/out")"
tl_stop hs
rc=$?
# real time: a slip is a stall of over 100 ms. How many depends on the
# machine's load (a timing figure, not behaviour): printed, not judged;
# the summary line must be there.
slips=$(sed -n 's/^host-sim: CAN: .*, \([0-9]*\) slips$/\1/p' "$tmp/hs.out")
if [ "$rc" -eq 0 ] && [ -n "$slips" ]; then
	pass "host-sim: SIGTERM, exit 0, kept real time: $(grep '^host-sim: CAN:' "$tmp/hs.out")"
else
	fail "host-sim exit $rc: $(cat "$tmp/hs.out")"
fi

tl_end
