#!/bin/bash
# test_bus.sh - host-sim's CAN link as a bus (slcan-tcp), end to end:
#  - two hosts at once: `feederctl monitor --keep-alive` on one connection
#    keeps a drive alive that `set` and `start` on others started; 2.5 s of
#    feeder time later (cmd_timeout_ms 1 s) it still runs, and the monitor
#    saw it run (when the newest connection replaced the old, the monitor
#    was cut off and the drive stopped on the command timeout);
#  - --nodes 3: three feeders on the bus, `scan` lists nodes 1, 2 and 3,
#    each answers its own commands, the JSON on stdout is one array of
#    three objects with three different uids (and nothing else on stdout);
#  - --nodes 2 --node 5: both at id 5 (factory-fresh feeders share one):
#    both take the commands sent to node 5;
#    --node 1,2 with --nodes 3 refused.
# The keep-alive's 2.5 s is feeder time (host-sim --can-log, tests/lib): a
# loaded machine slows host-sim, and a wall-clock sleep would be a shorter
# wait for the feeder. Usage: tests/e2e/test_bus.sh (needs build/host/host-sim,
# feederctl). CPU: about 2.5 s.
. "$(dirname "$0")/../lib/lib.sh"
for b in "$HS" "$FC"; do
	[ -x "$b" ] || { echo "FAIL: $b not built (make $b)"; exit 1; }
done

# tl_nodes NAME ARGS...: host-sim --nodes N on slcan-tcp in the background
# (tl_spawn), PORT and CAN from its banner: --port-file (tl_host_sim) takes
# one feeder, not --nodes
tl_nodes() {
	tl_n=$1
	shift
	tl_spawn "$tl_n" "$HS" --can slcan-tcp:127.0.0.1:0 "$@"
	tl_until "grep -qs '^host-sim: CAN on 127\.0\.0\.1:[0-9]* (slcan-tcp)' '$T/$tl_n.err' '$T/$tl_n.out'" "$tl_n" ||
		{ fail "host-sim $* did not start: $(cat "$T/$tl_n.out" "$T/$tl_n.err")"; return 1; }
	PORT=$(sed -n 's/^host-sim: CAN on 127\.0\.0\.1:\([0-9]*\) (slcan-tcp).*/\1/p' "$T/$tl_n.err" "$T/$tl_n.out" | head -n 1)
	CAN=slcan-tcp:127.0.0.1:$PORT
}

# ---- two hosts: a monitor keeps alive what another started ----
if tl_host_sim one --seconds 30 --json --can-log "$T/one.log"; then
	C=(--can "$CAN" --timeout-ms 3000)
	tl_spawn mon "$FC" "${C[@]}" monitor --keep-alive
	# the monitor on the bus (it has read cmd_timeout_ms and keeps alive)
	# before the drive starts: a loaded machine may take a while
	tl_wait_line "$T/mon.err" "keep-alive: a HeartbeatRequest" mon || fail "the monitor did not start: $(cat "$T/mon.err")"
	"$FC" "${C[@]}" set --voltage 120 --freq 250 >/dev/null && "$FC" "${C[@]}" start >/dev/null 2>&1 ||
		fail "set/start with a monitor on the bus"
	tl_feeder_wait "$T/one.log" 2.5 one || fail "2.5 s of feeder time did not pass"
	st=$("$FC" "${C[@]}" status 2>&1 | head -1)
	case "$st" in
	*"node 1: running"*) pass "the drive still runs 2.5 s after start, kept alive by the other host's monitor" ;;
	*) fail "the drive did not stay alive with a monitor on another connection: $st" ;;
	esac
	tl_stop mon
	if grep -q "running.*120.0 V" "$T/mon.out"; then pass "the monitor saw the drive run"; else
		fail "the monitor did not see the drive run: $(tail -n 3 "$T/mon.out")"; fi
	tl_stop one
	if $PY -c 'import json,sys; o=json.load(open(sys.argv[1])); sys.exit(0 if o["state"] in ("running","stopping","idle") and len(o["uid"]) == 24 else 1)' "$T/one.out"; then
		pass "--can --json: stdout is the JSON object alone, the banner on stderr"
	else
		fail "--can --json stdout: $(head -c 300 "$T/one.out")"
	fi
else
	fail "host-sim for the two hosts (above)"
fi

# ---- three feeders on one bus ----
# (host-sim's --can-log takes one feeder: the two waits below for a started
# drive to ramp are short wall-clock sleeps, as the state is checked, not
# a duration)
if tl_nodes three --nodes 3 --seconds 30 --json; then
	C=(--can "$CAN" --timeout-ms 2000)
	scan=$("$FC" "${C[@]}" --node 0 scan 2>&1)
	if [ "$(grep -c '^node [123]: idle' <<<"$scan")" -eq 3 ]; then pass "scan lists the three feeders"; else
		fail "scan on --nodes 3: $scan"; fi
	"$FC" "${C[@]}" --node 2 set-param cmd_timeout_ms 0 >/dev/null && "$FC" "${C[@]}" --node 2 set --voltage 90 --freq 250 \
		>/dev/null && "$FC" "${C[@]}" --node 2 start >/dev/null 2>&1 || fail "set-param, set and start on node 2"
	sleep 0.3
	s2=$("$FC" "${C[@]}" --node 2 status 2>&1 | head -1)
	s3=$("$FC" "${C[@]}" --node 3 status 2>&1 | head -1)
	case "$s2/$s3" in
	*"node 2: r"[au]*"/"*"node 3: idle"*) pass "each feeder answers its own commands" ;;
	*) fail "node 2 and 3 after start on node 2: $s2 / $s3" ;;
	esac
	tl_stop three
	if $PY -c '
import json, sys
a = json.load(open(sys.argv[1]))
assert isinstance(a, list) and len(a) == 3, a
uids = [o["uid"] for o in a]
assert len(set(uids)) == 3, uids
states = [o["state"] for o in a]
assert states[0] == "idle" and states[1] in ("ramping", "running") and states[2] == "idle", states
' "$T/three.out"; then pass "--nodes 3 --json: one array, three objects, three uids"; else
		fail "--nodes 3 --json: $(head -c 400 "$T/three.out")"; fi
fi

# ---- factory-fresh: two feeders at one id ----
if tl_nodes same --nodes 2 --node 5 --seconds 30 --json; then
	C=(--can "$CAN" --timeout-ms 1500 --node 5)
	"$FC" "${C[@]}" set-param cmd_timeout_ms 0 >/dev/null 2>&1
	"$FC" "${C[@]}" set --voltage 80 --freq 250 >/dev/null 2>&1
	"$FC" "${C[@]}" start >/dev/null 2>&1
	sleep 0.3
	tl_stop same
	if $PY -c '
import json, sys
a = json.load(open(sys.argv[1]))
assert all(o["state"] in ("ramping", "running") for o in a) and len(a) == 2, a
assert a[0]["uid"] != a[1]["uid"]
' "$T/same.out" 2>/dev/null; then pass "--nodes 2 --node 5: both feeders at id 5 took the commands to node 5"; else
		fail "--nodes 2 --node 5: $(head -c 300 "$T/same.out")"; fi
fi
out=$("$HS" --can slcan-tcp:127.0.0.1:0 --nodes 3 --node 1,2 --seconds 1 2>&1)
rc=$?
[ "$rc" -eq 2 ] && grep -q "2 ids for 3 feeders" <<<"$out" && pass "--node 1,2 --nodes 3 refused" ||
	fail "--node 1,2 --nodes 3: exit $rc: $out"
out=$("$HS" --nodes 2 --voltage 100 --freq 250 --seconds 1 2>&1)
rc=$?
[ "$rc" -eq 2 ] && grep -q "needs --can" <<<"$out" && pass "--nodes without --can refused" ||
	fail "--nodes without --can: exit $rc: $out"

tl_end
