#!/bin/bash
# test_bus.sh - host-sim's CAN link as a bus (slcan-tcp), end to end:
#  - two hosts at once: `feederctl monitor --keep-alive` on one connection
#    keeps a drive alive that `set` and `start` on others started; 2.5 s
#    later (cmd_timeout_ms 1 s) it still runs, and the monitor saw it run
#    (when the newest connection replaced the old, the monitor was cut off
#    and the drive stopped on the command timeout);
#  - --nodes 3: three feeders on the bus, `scan` lists nodes 1, 2 and 3,
#    each answers its own commands, the JSON on stdout is one array of
#    three objects with three different uids (and nothing else on stdout);
#  - --nodes 2 --node 5: both at id 5 (factory-fresh feeders share one):
#    both take the commands sent to node 5;
#    --node 1,2 with --nodes 3 refused.
# Usage: tests/e2e/test_bus.sh (needs build/host/host-sim, feederctl). ~8 s.
set -u
cd "$(dirname "$0")/../.."
HS=build/host/host-sim
FC=build/host/feederctl
PY=/usr/bin/python3
for b in "$HS" "$FC"; do
	[ -x "$b" ] || { echo "FAIL: $b not built (make $b)"; exit 1; }
done
tmp=$(mktemp -d)
PIDS=()
cleanup() {
	for p in "${PIDS[@]}"; do kill "$p" 2>/dev/null; done
	wait 2>/dev/null
	rm -rf "$tmp"
}
trap cleanup EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
pass() { echo "PASS: $*"; }

# start_sim NAME ARGS...: host-sim in the background, its port in $PORT
start_sim() {
	local name=$1
	shift
	"$HS" --can slcan-tcp:127.0.0.1:0 "$@" >"$tmp/$name.out" 2>"$tmp/$name.err" &
	PIDS+=($!)
	SIM_PID=$!
	PORT=
	for _ in $(seq 200); do
		PORT=$(sed -n 's/^host-sim: CAN on 127\.0\.0\.1:\([0-9]*\) (slcan-tcp).*/\1/p' "$tmp/$name.err" "$tmp/$name.out")
		[ -n "$PORT" ] && break
		sleep 0.05
	done
	[ -n "$PORT" ] || { fail "host-sim $* did not start: $(cat "$tmp/$name.out" "$tmp/$name.err")"; return 1; }
}

# ---- two hosts: a monitor keeps alive what another started ----
if start_sim one --seconds 30 --json; then
	C=(--can "slcan-tcp:127.0.0.1:$PORT" --timeout-ms 3000)
	"$FC" "${C[@]}" monitor --keep-alive >"$tmp/mon" 2>&1 &
	MON=$!
	PIDS+=($MON)
	# the monitor on the bus (it has read cmd_timeout_ms and keeps alive)
	# before the drive starts: a loaded machine may take a while
	for _ in $(seq 100); do
		grep -q "keep-alive: a HeartbeatRequest" "$tmp/mon" && break
		sleep 0.05
	done
	"$FC" "${C[@]}" set --voltage 120 --freq 250 >/dev/null && "$FC" "${C[@]}" start >/dev/null 2>&1 ||
		fail "set/start with a monitor on the bus"
	sleep 2.5
	st=$("$FC" "${C[@]}" status 2>&1 | head -1)
	case "$st" in
	*"node 1: running"*) pass "the drive still runs 2.5 s after start, kept alive by the other host's monitor" ;;
	*) fail "the drive did not stay alive with a monitor on another connection: $st" ;;
	esac
	kill "$MON" 2>/dev/null
	wait "$MON" 2>/dev/null
	if grep -q "running.*120.0 V" "$tmp/mon"; then pass "the monitor saw the drive run"; else
		fail "the monitor did not see the drive run: $(tail -3 "$tmp/mon")"; fi
	kill "$SIM_PID"
	wait "$SIM_PID"
	if $PY -c 'import json,sys; o=json.load(open(sys.argv[1])); sys.exit(0 if o["state"] in ("running","stopping","idle") and len(o["uid"]) == 24 else 1)' "$tmp/one.out"; then
		pass "--can --json: stdout is the JSON object alone, the banner on stderr"
	else
		fail "--can --json stdout: $(head -c 300 "$tmp/one.out")"
	fi
fi

# ---- three feeders on one bus ----
if start_sim three --nodes 3 --seconds 30 --json; then
	C=(--can "slcan-tcp:127.0.0.1:$PORT" --timeout-ms 2000)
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
	kill "$SIM_PID"
	wait "$SIM_PID"
	if $PY -c '
import json, sys
a = json.load(open(sys.argv[1]))
assert isinstance(a, list) and len(a) == 3, a
uids = [o["uid"] for o in a]
assert len(set(uids)) == 3, uids
states = [o["state"] for o in a]
assert states[0] == "idle" and states[1] in ("ramping", "running") and states[2] == "idle", states
' "$tmp/three.out"; then pass "--nodes 3 --json: one array, three objects, three uids"; else
		fail "--nodes 3 --json: $(head -c 400 "$tmp/three.out")"; fi
fi

# ---- factory-fresh: two feeders at one id ----
if start_sim same --nodes 2 --node 5 --seconds 30 --json; then
	C=(--can "slcan-tcp:127.0.0.1:$PORT" --timeout-ms 1500 --node 5)
	"$FC" "${C[@]}" set-param cmd_timeout_ms 0 >/dev/null 2>&1
	"$FC" "${C[@]}" set --voltage 80 --freq 250 >/dev/null 2>&1
	"$FC" "${C[@]}" start >/dev/null 2>&1
	sleep 0.3
	kill "$SIM_PID"
	wait "$SIM_PID"
	if $PY -c '
import json, sys
a = json.load(open(sys.argv[1]))
assert all(o["state"] in ("ramping", "running") for o in a) and len(a) == 2, a
assert a[0]["uid"] != a[1]["uid"]
' "$tmp/same.out" 2>/dev/null; then pass "--nodes 2 --node 5: both feeders at id 5 took the commands to node 5"; else
		fail "--nodes 2 --node 5: $(head -c 300 "$tmp/same.out")"; fi
fi
out=$("$HS" --can slcan-tcp:127.0.0.1:0 --nodes 3 --node 1,2 --seconds 1 2>&1)
rc=$?
[ "$rc" -eq 2 ] && grep -q "2 ids for 3 feeders" <<<"$out" && pass "--node 1,2 --nodes 3 refused" ||
	fail "--node 1,2 --nodes 3: exit $rc: $out"
out=$("$HS" --nodes 2 --voltage 100 --freq 250 --seconds 1 2>&1)
rc=$?
[ "$rc" -eq 2 ] && grep -q "needs --can" <<<"$out" && pass "--nodes without --can refused" ||
	fail "--nodes without --can: exit $rc: $out"

[ "$failures" -eq 0 ] && echo "test_bus: all passed" || echo "test_bus: $failures failed"
[ "$failures" -eq 0 ]
