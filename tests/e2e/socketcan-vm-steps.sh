# socketcan-vm-steps.sh - the checks of tests/e2e/test-socketcan-vm.sh, run
# inside the test VM (busybox sh): the socketcan
# transport's own checks (/vm/can-checks.sh, can-vm-test), then host-sim
# (static, /bin/host-sim, params /vm/params.ini) on vcan0 driven by can-utils
# and feederctl. What it checks: test-socketcan-vm.sh's header. Exit 0 when
# all passed. Run by test-socketcan-vm.sh in a VM boot of its own, and by
# tests/e2e/test-slcan-vm.sh after its SLCAN checks in the same boot (make
# test: one VM boot for the three VM tests).
set -u
fail() { echo "FAIL: $*"; [ -f /tmp/hs.out ] && cat /tmp/hs.out; exit 1; }
S=${VM_SLOWDOWN:-1}
echo "VM_SLOWDOWN $S (the VM against the host: every wait below is scaled by it)"
# the transport's own checks first, on vcan0 before host-sim opens it
if sh /vm/can-checks.sh; then
	echo "PASS: socketcan transport (can-vm-test against can-utils on vcan0)"
	can_rc=0
else
	echo "FAIL: socketcan transport (can-vm-test against can-utils on vcan0)"
	can_rc=1
fi
now_cs() { read -r up _ </proc/uptime; echo "${up%.*}${up#*.}"; }
# waits until file $1 has a line matching the basic regex $2, for up to $3
# seconds (default 5) times S
wait_for() {
	i=0
	n=$(((${3:-5} * 20) * S))
	until grep -q "$2" "$1" 2>/dev/null; do
		i=$((i + 1)); [ "$i" -le "$n" ] || fail "no '$2' in $1 within ${3:-5} s x $S: $(tail -5 "$1")"
		sleep 0.05
	done
}
# feederctl's answer timeout: 1 s x S (at most its 60 s)
TMO=$((1000 * S)); [ "$TMO" -le 60000 ] || TMO=60000
F() { feederctl --can socketcan:vcan0 --timeout-ms "$TMO" "$@"; }

host-sim --params /vm/params.ini --can socketcan:vcan0 --port-file /tmp/hs.port --seconds $((60 * S)) >/tmp/hs.out 2>&1 &
hs=$!
t0=$(now_cs)
# host-sim's start-up is floating point, slowed more than the calibration
# (seen: 1-3.3 s per unit of VM_SLOWDOWN): 15 s x S, until its port file
# names the interface it has open
wait_for /tmp/hs.port "^vcan0$" 15
# and its first line says so (printed just after the port file)
wait_for /tmp/hs.out "^host-sim: CAN on vcan0 (socketcan), node 1, 500000 bit/s, real time$" 5
echo "$(head -1 /tmp/hs.out) (after $(((($(now_cs) - t0)) * 10)) ms)"
candump -L vcan0 >/tmp/dump &
dump=$!
i=0
until [ "$(grep -c '^ *vcan0 .* raw$' /proc/net/can/rcvlist_all)" -ge 1 ] && [ -s /tmp/dump ]; do
	i=$((i + 1)); [ "$i" -le $((100 * S)) ] || fail "candump does not listen"
	sleep 0.05
done

echo "== 1. can-utils"
echo "host-sim's filters in the kernel (/proc/net/can/rcvlist_fil):"
grep -i "vcan0" /proc/net/can/rcvlist_fil | sed 's/^/  /'
# mask 800007f0: CAN_EFF_FLAG (standard frames only) | 0x7F0
grep -qi "vcan0 *020 *800007f0 " /proc/net/can/rcvlist_fil || fail "no filter 020/7F0 (node 1's commands)"
grep -qi "vcan0 *000 *800007f0 " /proc/net/can/rcvlist_fil || fail "no filter 000/7F0 (broadcast commands)"
# cmd_timeout_ms 0 (SetParam 4 = 0): the VM's speed must not decide whether
# the drive times out between two commands (test_feederctl.sh tests that)
cansend vcan0 025#0400000000 || fail "cansend SetParam"
wait_for /tmp/dump " vcan0 034#0400000000$"
cansend vcan0 022#DC05A8610000 || fail "cansend SetDrive"   # 150.0 V, 250.00 Hz, ramp 0
wait_for /tmp/dump " vcan0 032#02$"
cansend vcan0 021#01 || fail "cansend Enable"
wait_for /tmp/dump " vcan0 032#01$"
cansend vcan0 022#00 || fail "cansend bad SetDrive"          # 1 byte: BadLength
wait_for /tmp/dump " vcan0 031#0202$"
cansend vcan0 042#DC05A8610000                                # node 2: not us
cansend vcan0 033#0000000000000000                            # a Status: not a command
i=0
until hb=$(grep -c " vcan0 030#" /tmp/dump); st=$(grep -c " vcan0 033#" /tmp/dump); [ "$hb" -ge 3 ] && [ "$st" -ge 15 ]; do
	i=$((i + 1)); [ "$i" -le $((100 * S)) ] || break
	sleep 0.05
done
[ "$hb" -ge 3 ] || fail "only $hb Heartbeats"
[ "$st" -ge 15 ] || fail "only $st Status frames"
grep -q " vcan0 05[0-9A-F]#" /tmp/dump && fail "node 2's frame was answered"
[ "$(grep -c ' vcan0 031#' /tmp/dump)" -eq 1 ] || fail "more than one CommandReject"
echo "candump: SetDrive and Enable acknowledged (032#02, 032#01), bad length rejected (031#0202), $hb Heartbeats, $st Status; last:"
grep " vcan0 03[0-3]#" /tmp/dump | tail -3 | sed 's/^([0-9.]*) /  /'

echo "== 2. feederctl --can socketcan:vcan0"
settled=""
prev=""
stable=0
i=0
while [ "$i" -lt $((40 * S)) ]; do
	i=$((i + 1))
	line=$(F status) || fail "feederctl status: $line"
	speed=$(echo "$line" | sed -n 's/.*speed \(-\{0,1\}[0-9.]*\) mm\/s$/\1/p')
	case $line in *": running,"*) ;; *) sleep 0.2; continue ;; esac
	if [ -n "$prev" ] && awk -v a="$speed" -v b="$prev" 'BEGIN { d = a - b; exit !(d <= 0.05 && d >= -0.05) }'; then
		stable=$((stable + 1))
	else
		stable=0
	fi
	prev=$speed
	if [ "$stable" -ge 3 ]; then settled=$speed; break; fi
	sleep 0.2
done
[ -n "$settled" ] || fail "the speed did not settle: $line"
awk -v s="$settled" 'BEGIN { exit !(s >= 6.2 && s <= 7.5) }' || fail "settled at $settled mm/s, not near 6.8"
echo "$line"
echo "settled at $settled mm/s"
out=$(F get vmax_dV) && [ "$out" = "node 1: vmax_dV = 2500 (0.1 V)" ] || fail "get: $out"
echo "$out"
out=$(F set-param status_ms 50) && [ "$out" = "node 1: status_ms = 50 (ms (0 off))" ] || fail "set-param: $out"
echo "$out"
out=$(F set --voltage 150 --freq 320); rc=$?
[ "$rc" -eq 1 ] && [ "$out" = "node 1: set 150.0 V 320.00 Hz ramp 0 ms: rejected: out-of-range: 320.00 Hz is above fmax_cHz 310.00 Hz" ] || fail "rejection: $rc $out"
echo "$out (exit $rc)"
out=$(feederctl --can socketcan:vcan0 --timeout-ms $((300 * S)) scan) && [ "$out" = "node 1: running, faults none, notices config-reset, serial 4853494d0000000000000001" ] || fail "scan: $out"
echo "scan: $out"
out=$(F stop) && [ "$out" = "node 1: stop: accepted" ] || fail "stop: $out"
echo "$out"
i=0
until out=$(F status) && case $out in "node 1: idle,"*) true ;; *) false ;; esac; do
	i=$((i + 1)); [ "$i" -le $((20 * S)) ] || fail "not idle: $out"
	sleep 0.1
done
echo "$out"
out=$(feederctl --can socketcan:vcan0 --node 9 --timeout-ms 300 status 2>&1); rc=$?
[ "$rc" -eq 3 ] || fail "node 9: exit $rc: $out"
echo "node 9: exit 3 ($out)"

kill "$dump"
kill -TERM "$hs"
wait "$hs" || fail "host-sim exit status $?"
tail -2 /tmp/hs.out
echo "all socketcan checks passed"
exit "$can_rc"
