#!/bin/bash
# test-slcan-vm.sh - SocketCAN all the way to the image: the
# kernel's SLCAN line discipline in the test VM (tests/vm/run-in-vm.sh),
# slcand on a serial port of the VM, and can-utils / feederctl on slcan0,
# as a user with a USB-SLCAN adapter would do it. Two targets, one VM boot:
#
#   slcan0  /dev/ttyS3 = a TCP client of the QEMU netduinoplus2 board's
#           USART1 (its SLCAN adapter): the STM32 image
#           build/qemu-netduinoplus2/feeder.elf, started with the very
#           command `make qemu` runs (taken from `make -n qemu`, monitor
#           on stdio, which this script holds on a FIFO to say 'quit');
#   slcan1  /dev/ttyS4 = the pty of host-sim --can slcan-pty, running on
#           this machine (full speed), handed to the VM as a host tty.
#
# On each, from inside the VM, every step printed:
#   1. the serial wire: the adapter answers V (the board drops bytes
#      until its firmware has enabled USART1, so this also waits for it),
#      refuses S5 (BEL) and accepts S6 (CR), the rate slcand asks for;
#   2. slcand -o -c -f -s6 (500 kbit/s) attaches N_SLCAN; the interface is
#      a CAN device (ARPHRD_CAN 280) and goes up;
#   3. candump sees the Heartbeat (0x030) and Status (0x033);
#   4. cansend: SetParam cmd_timeout_ms 0 (ParamValue), SetDrive and
#      Enable (CommandAck 032#02, 032#01), a SetDrive of 1 byte
#      (CommandReject 031#0202), Enable 0 (ack);
#   5. feederctl --can socketcan:IFACE (static): info, status, set-param,
#      set, a rejected set (exit 1), start (running at 150 V 250 Hz),
#      stop (idle), a node that is not there (exit 3);
#   6. slcand ended (IF gone) and started again, the frames back: what a
#      step that resets the board (flash) needs, since a reset closes the
#      board's SLCAN channel;
#   7. (the board only) feederctl --can socketcan:slcan0 flash --no-reset
#      of version 1.0.1 (build/qemu-v101, built if missing) into slot B,
#      BootCommand Reset (cansend 02E#01), step 6 again (the reset closed
#      the board's channel), and info: firmware 1.0.1, slot B confirmed and
#      running.
# The steps are functions run per target from STEPS (see "Adding a step"
# at the end of tests/vm/README.md).
# Then, in the same boot, tests/e2e/test-socketcan-vm.sh's checks
# (tests/e2e/socketcan-vm-steps.sh: the socketcan transport's, and host-sim
# on vcan0 with can-utils and feederctl), reported on lines of their own:
# make test runs them here, one VM boot (~6.5 CPU s) for the three VM tests
# (test-socketcan-vm.sh, tests/can/test-socketcan-vm.sh alone boot their own).
# The board's QEMU burns a core for every wall second it runs (-icount
# sleep=off: its guest never idles), so it starts stopped (-S: listening on
# its port, no instruction run) and runs only through the board's steps:
# the VM prints @@board-run before them (this script says 'cont' on the
# monitor) and @@board-done after them ('quit'), not through the VM's boot
# (~16 s) and the host-sim half.
#
# Usage: tests/e2e/test-slcan-vm.sh [run-in-vm.sh options]
# Needs: the image (make firmware BOARD=qemu-netduinoplus2),
# build/host/host-sim and build/host/static/feederctl (make test-programs),
# qemu-system-arm and the VM's packages (tests/vm/README.md).
# Every wait inside the VM is a budget on this host times VM_SLOWDOWN.
#
# run-tests: cores 1.15 (the runner's hint: what it uses, the VM's TCG, the
# board's QEMU through the board's steps and host-sim's real-time plant: 83
# CPU s in 73 s of wall on an idle machine, fresh clone; a cost recorded
# under contention understates it, and packed beside more than it leaves
# room for, host-sim fell behind the VM's budgets. At 1.5 it did not fit
# beside test_qemu_update.sh, so it ran after it, the suite's tail, with a
# third of a core idle)
. "$(dirname "$0")/../lib/lib.sh"
ELF=build/qemu-netduinoplus2/feeder.elf
FC=build/host/static/feederctl
HS_STATIC=build/host/static/host-sim   # the socketcan checks' (in the VM)
CVT=build/host/tests/can/can-vm-test
# version N+1 for the flash step: built by make test-programs (e2e.mk's
# qemu-v101); when the script runs alone, here
N1=build/qemu-v101
for b in "$ELF" "$HS" "$FC" "$HS_STATIC" "$CVT"; do
	[ -e "$b" ] || { echo "FAIL: $b not built (make $b)"; exit 1; }
done
[ -e $N1/feeder.update ] || env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make -j2 qemu-v101 >/dev/null ||
	{ echo "FAIL: make qemu-v101"; exit 1; }

start=$(date +%s%N)
say() { echo "slcan-vm: $*"; }
TMP=$T
arm_pid=""
cleanup() {
	if [ -n "$arm_pid" ]; then
		echo quit >&7 2>/dev/null # the monitor's quit, then (after 5 s) a kill
		TL_WAIT_S=5 tl_until "! kill -0 $arm_pid 2>/dev/null" || true
		kill "$arm_pid" 2>/dev/null
	fi
	tl_cleanup
}
trap cleanup EXIT

# A free TCP port on the loopback for the board's USART1 (make qemu's
# command takes a port number).
port=$(tl_free_port) || { echo "FAIL: no free TCP port"; exit 1; }

# The command `make qemu` runs, for this port (make -n: nothing is run or
# built; a stale image would show up as build commands before it).
qemu_cmd=$(env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make -s -n qemu QEMU_PORT="$port" | grep -E '^[^ ]*qemu-system-arm ' | tail -n 1)
case $qemu_cmd in
*" -serial tcp:127.0.0.1:$port,server,nowait,nodelay "*) ;;
*) echo "FAIL: 'make -n qemu QEMU_PORT=$port' gave no qemu command with USART1 on port $port: '$qemu_cmd'"; exit 1 ;;
esac
say "board: $qemu_cmd"
mkfifo "$TMP/monitor"
# shellcheck disable=SC2086 # the command line from make, split as make's shell would
$qemu_cmd -S <"$TMP/monitor" >"$TMP/arm.log" 2>&1 &
arm_pid=$!
exec 7>"$TMP/monitor" # the monitor's stdin stays open until 'quit'

# host-sim's pty (its path in the port file once it is open)
tl_spawn hs "$HS" --can slcan-pty --port-file "$T/hs.port" --seconds 3600
tl_wait_file "$T/hs.port" hs || { echo "FAIL: host-sim wrote no pty: $(cat "$T/hs.out" "$T/hs.err")"; exit 1; }
pty=$(cat "$T/hs.port")
say "host-sim: slcan-pty $pty"
kill -0 "$arm_pid" 2>/dev/null || { echo "FAIL: the board's QEMU stopped: $(cat "$TMP/arm.log")"; exit 1; }

# ttyS3: a TCP client of USART1 (reconnect: it retries if QEMU is not
# listening yet); ttyS4: host-sim's pty as a host serial line.
cat >"$TMP/vm.sh" <<'VM'
# --- runs inside the VM (busybox sh) ---
set -u
S=${VM_SLOWDOWN:-1}
T=""     # the target of the running step (for messages)
fail() { echo "FAIL [$T]: $*"; exit 1; }
say() { echo "[$T] $*"; }
echo "VM_SLOWDOWN $S (the VM against the host: every wait below is scaled by it)"
# wait_for FILE REGEX [SECONDS]: until FILE has a line matching the basic
# REGEX, for up to SECONDS (default 5) x S
wait_for() {
	budget "${3:-5}"
	until grep -q "$2" "$1" 2>/dev/null; do
		in_budget || fail "no '$2' in $1 within ${3:-5} s x $S: $(tail -3 "$1")"
		sleep 0.05
	done
}
# budget SECONDS: start a wait of SECONDS x S (in the VM's clock, so a
# slow check does not stretch it); in_budget: true until it is spent
now_cs() { read -r up _ </proc/uptime; echo "${up%.*}${up#*.}"; }
budget() { end_cs=$(($(now_cs) + $1 * 100 * S)); }
in_budget() { [ "$(now_cs)" -le "$end_cs" ]; }
# feederctl's answer timeout: 1 s x S (at most its 60 s)
TMO=$((1000 * S)); [ "$TMO" -le 60000 ] || TMO=60000
F() { feederctl --can "socketcan:$IF" --timeout-ms "$TMO" "$@"; }

# 1. the serial wire: V until the adapter answers V<4 hex digits>, each
# V after a C: the board's adapter keeps its channel open across the MCU's
# reset, as a USB adapter would, so a C that slcand sent while the board
# was resetting (its USART off) may be lost, and the frames would stream
# into the answers below; a host opening the line closes it first
step_wire() {
	stty -F "$TTY" raw -echo 115200 || fail "stty $TTY"
	exec 3<>"$TTY"
	: >"/tmp/$IF.v"
	budget 5
	until grep -q "V[0-9A-Fa-f]\{4\}$(printf '\r')" "/tmp/$IF.v"; do
		in_budget || fail "no answer to V on $TTY: $(od -c "/tmp/$IF.v" | head -2)"
		printf '\rC\rV\r' >&3
		(timeout 1 cat <&3 >>"/tmp/$IF.v"; true) 2>/dev/null # no "Terminated" from the shell
	done
	say "$TTY answers V: $(grep -o "V[0-9A-Fa-f]\{4\}" "/tmp/$IF.v" | tail -n 1)"
	# the bit rate slcand will ask for: S6 (500 kbit/s) accepted (CR), S5 refused (BEL)
	[ "$(reply S5)" = 007 ] || fail "S5 (250 kbit/s) not refused with BEL: '$(reply_was)'"
	[ "$(reply S6)" = 015 ] || fail "S6 (500 kbit/s) not accepted with CR: '$(reply_was)'"
	exec 3>&-
	say "$TTY: S5 refused (BEL), S6 accepted (CR)"
}
# reply CMD: send CMD CR on fd 3, print the first byte of the answer (octal)
reply() {
	# (what V left was read by the loop above: its last read lasted 1 s)
	printf '%s\r' "$1" >&3
	timeout $((2 * S)) head -c 1 <&3 >/tmp/reply
	od -An -bv /tmp/reply | tr -d ' \n'
}
reply_was() { od -c /tmp/reply | head -n 1; }

# 2. slcand attaches the line discipline at 500 kbit/s (-s6), opens the channel
step_slcand() {
	slcand -o -c -f -s6 -F "$TTY" "$IF" >"/tmp/$IF.slcand" 2>&1 &
	eval "slcand_$IF=\$!"
	budget 5
	until [ -e "/sys/class/net/$IF" ]; do
		in_budget || fail "slcand made no $IF: $(cat "/tmp/$IF.slcand")"
		sleep 0.05
	done
	[ "$(cat "/sys/class/net/$IF/type")" = 280 ] || fail "$IF is not a CAN device (type $(cat "/sys/class/net/$IF/type"))"
	ip link set "$IF" up || fail "ip link set $IF up"
	say "slcand -o -c -f -s6 $TTY $IF: $IF up, type 280 (ARPHRD_CAN), flags $(cat "/sys/class/net/$IF/flags")"
	candump -L "$IF" >"/tmp/$IF.dump" &
	eval "dump_$IF=\$!"
}

# slcan_close: stop candump and slcand on IF; the kernel removes IF when
# slcand restores the tty's line discipline
slcan_close() {
	eval "kill \$dump_$IF \$slcand_$IF; wait \$dump_$IF \$slcand_$IF" 2>/dev/null
	budget 5
	while [ -e "/sys/class/net/$IF" ]; do
		in_budget || fail "$IF still there after slcand ended"
		sleep 0.05
	done
}

# 6. close and open again, as after a reset of the board, which closes its
# SLCAN channel (the kernel's slcan sends no O on ifup when slcand set the
# rate): what a step that resets the image (flash) calls afterwards
step_reopen() {
	slcan_close
	say "slcand ended: $IF gone"
	step_wire
	step_slcand
	step_periodic
}

# 3. the periodic frames through the kernel
step_periodic() {
	budget 5
	until hb=$(grep -c " $IF 030#" "/tmp/$IF.dump"); st=$(grep -c " $IF 033#" "/tmp/$IF.dump"); [ "$hb" -ge 3 ] && [ "$st" -ge 10 ]; do
		in_budget || fail "candump $IF: only $hb Heartbeats and $st Status"
		sleep 0.05
	done
	say "candump $IF: $hb Heartbeats (030), $st Status (033); last:"
	grep " $IF 03[03]#" "/tmp/$IF.dump" | tail -2 | sed 's/^([0-9.]*) /    /'
}

# 4. can-utils: commands answered
step_cansend() {
	cansend "$IF" 025#0400000000 || fail "cansend SetParam"   # cmd_timeout_ms 0
	wait_for "/tmp/$IF.dump" " $IF 034#0400000000$"
	say "cansend 025#0400000000 (SetParam cmd_timeout_ms 0): ParamValue 034#0400000000"
	cansend "$IF" 022#DC05A8610000 || fail "cansend SetDrive"  # 150.0 V, 250.00 Hz, ramp 0
	wait_for "/tmp/$IF.dump" " $IF 032#02$"
	say "cansend 022#DC05A8610000 (SetDrive 150 V 250 Hz): CommandAck 032#02"
	cansend "$IF" 021#01 || fail "cansend Enable"
	wait_for "/tmp/$IF.dump" " $IF 032#01$"
	say "cansend 021#01 (Enable): CommandAck 032#01"
	cansend "$IF" 022#00 || fail "cansend bad SetDrive"         # 1 byte: BadLength
	wait_for "/tmp/$IF.dump" " $IF 031#0202$"
	say "cansend 022#00 (SetDrive of 1 byte): CommandReject 031#0202 (SetDrive, BadLength)"
	n=$(grep -c " $IF 032#01$" "/tmp/$IF.dump")
	cansend "$IF" 021#00 || fail "cansend Enable 0"
	budget 5
	until [ "$(grep -c " $IF 032#01$" "/tmp/$IF.dump")" -gt "$n" ]; do
		in_budget || fail "Enable 0 not acknowledged"
		sleep 0.05
	done
	say "cansend 021#00 (Enable 0): CommandAck 032#01"
	[ "$(grep -c " $IF 031#" "/tmp/$IF.dump")" -eq 1 ] || fail "more than one CommandReject"
}

# 5. feederctl through the kernel stack
step_feederctl() {
	out=$(F info) || fail "feederctl info: $out"
	echo "$out" | sed "s/^/[$T] info: /"
	out=$(F set-param cmd_timeout_ms 0) && [ "$out" = "node 1: cmd_timeout_ms = 0 (ms (0 off))" ] || fail "set-param: $out"
	say "$out"
	out=$(F status) || fail "status: $out"
	echo "$out" | sed "s/^/[$T] status: /"
	case $out in "node 1: idle,"*) ;; *) fail "not idle before start: $out" ;; esac
	out=$(F set --voltage 150 --freq 320); rc=$?
	[ "$rc" -eq 1 ] && [ "$out" = "node 1: set 150.0 V 320.00 Hz ramp 0 ms: rejected: out-of-range: 320.00 Hz is above fmax_cHz 310.00 Hz" ] || fail "rejection: $rc $out"
	say "$out (exit $rc)"
	out=$(F set --voltage 150 --freq 250) && [ "$out" = "node 1: set 150.0 V 250.00 Hz ramp 0 ms: accepted" ] || fail "set: $out"
	say "$out"
	out=$(F start) && [ "$out" = "node 1: start: accepted" ] || fail "start: $out"
	say "$out"
	budget 10
	until out=$(F status) && case $out in "node 1: running,"*"; 150.0 V 250.00 Hz,"*) true ;; *) false ;; esac; do
		in_budget || fail "not running at 150 V 250 Hz: $out"
		sleep 0.1
	done
	echo "$out" | sed "s/^/[$T] status: /"
	out=$(F stop) && [ "$out" = "node 1: stop: accepted" ] || fail "stop: $out"
	say "$out"
	budget 10
	until out=$(F status) && case $out in "node 1: idle,"*) true ;; *) false ;; esac; do
		in_budget || fail "not idle: $out"
		sleep 0.1
	done
	echo "$out" | head -n 1 | sed "s/^/[$T] status: /"
	out=$(feederctl --can "socketcan:$IF" --node 9 --timeout-ms 300 status 2>&1); rc=$?
	[ "$rc" -eq 3 ] || fail "node 9: exit $rc: $out"
	say "node 9: exit 3 ($out)"
}

# 7. feederctl flash through the kernel's SLCAN (the board only): version
# 1.0.1 into slot B while the factory image (0.0.0-dev) runs from A, then
# BootCommand Reset (cansend); the reset closes the board's SLCAN channel
# (the board is its own adapter), so slcand is reopened (step_reopen); then
# info: 1.0.1 from B, confirmed (the image confirms once it hears the bus).
# QEMU's slot B is SRAM and A read-only: the one update a QEMU start allows
# (tests/qemu/test_qemu_update.sh)
step_flash() {
	[ "$T" = board ] || { say "flash: the board only (host-sim has no image slots)"; return 0; }
	out=$(F info) || fail "info before the flash: $out"
	echo "$out" | grep "slot" | sed "s/^/[$T] before: /"
	echo "$out" | grep -q "slot A: confirmed, version 0.0.0-dev, .*running" &&
		echo "$out" | grep -q "slot B: .*update target" || fail "before the flash: not A running, B the target: $out"
	# the transfer is acknowledged per 12-frame window: a slow VM wants more
	# than F's 1 s x S of silence (~55 s here for 45 KiB; feederctl's own
	# limit for a transfer is 120 s)
	t0=$(sed 's/ .*//' /proc/uptime)
	# (feederctl's --timeout-ms is at most 60000)
	ftmo=$((2000 * S)); [ "$ftmo" -le 60000 ] || ftmo=60000
	out=$(feederctl --can "socketcan:$IF" --timeout-ms "$ftmo" flash --no-reset /vm/feeder-v101.update 2>/tmp/flash.err); rc=$?
	echo "$out" | sed "s/^/[$T] flash: /"
	tail -n 1 /tmp/flash.err | sed "s/^/[$T] flash: /"
	[ "$rc" -eq 0 ] || fail "feederctl flash: exit $rc: $(tail -n 3 /tmp/flash.err)"
	echo "$out" | grep -q "slot B pending" || fail "flash: slot B not pending: $out"
	say "feederctl flash --no-reset over $IF: 1.0.1 into B ($(awk -v a="$t0" -v b="$(sed 's/ .*//' /proc/uptime)" 'BEGIN { printf "%.1f", b - a }') s in the VM)"
	n=$(grep -c " $IF 032#0E$" "/tmp/$IF.dump")
	cansend "$IF" 02E#01 || fail "cansend BootCommand Reset"
	budget 5
	until [ "$(grep -c " $IF 032#0E$" "/tmp/$IF.dump")" -gt "$n" ]; do
		in_budget || fail "BootCommand Reset not acknowledged (CommandAck 032#0E)"
		sleep 0.05
	done
	say "cansend 02E#01 (BootCommand Reset): CommandAck 032#0E; the board resets into slot B"
	step_reopen
	budget 30
	until out=$(F info) && echo "$out" | grep -q "slot B: confirmed, version 1.0.1, .*running"; do
		in_budget || fail "after the reset: not 1.0.1 confirmed in B within 30 s x $S: $out"
		sleep 0.2
	done
	echo "$out" | sed "s/^/[$T] after: /"
	echo "$out" | grep -q "firmware 1.0.1 on" && echo "$out" | grep -q "slot A: confirmed, version 0.0.0-dev" ||
		fail "after the flash: $out"
	say "info after the reset: firmware 1.0.1, slot B confirmed and running, A kept"
}

# The steps, in order, for each target. A step is a function of the
# target's TTY and IF; append new ones here.
STEPS="wire slcand periodic cansend feederctl reopen flash"
# (a subshell: a failed step ends the SLCAN checks, not the socketcan ones)
(
	for target in "board /dev/ttyS3 slcan0" "host-sim /dev/ttyS4 slcan1"; do
		set -- $target
		T=$1 TTY=$2 IF=$3
		echo "== $T: $TTY -> $IF"
		[ "$T" = board ] && echo "@@board-run" # the host starts the stopped board
		for s in $STEPS; do
			t0=$(sed 's/ .*//' /proc/uptime)
			"step_$s"
			say "step $s done ($(awk -v a="$t0" -v b="$(sed 's/ .*//' /proc/uptime)" 'BEGIN { printf "%.1f", b - a }') s in the VM)"
		done
		slcan_close
		[ "$T" = board ] && echo "@@board-done" # ... and ends it
	done
	echo "all slcan checks passed"
)
slcan_rc=$?
echo "@@board-done" # (if a board step failed: the host ends it now)
echo "@@slcan-rc $slcan_rc"
echo "== socketcan: tests/e2e/socketcan-vm-steps.sh (test-socketcan-vm.sh's checks, this boot)"
sh /vm/socketcan-steps.sh
sc_rc=$?
echo "@@socketcan-rc $sc_rc"
[ "$slcan_rc" -eq 0 ] && [ "$sc_rc" -eq 0 ]
VM
# The VM's lines pass through; @@board-run and @@board-done start and end
# the board's QEMU (its monitor, fd 7).
board_ran=0 board_alive=1 slcan_rc="" sc_rc=""
mkfifo "$TMP/vm.out"
tests/vm/run-in-vm.sh --timeout 900 "$@" --bin "$FC" --file "$N1/feeder.update:/vm/feeder-v101.update" \
	--bin "$HS_STATIC" --bin "$CVT" --file model/params/chao2007.ini:/vm/params.ini \
	--file tests/can/socketcan-vm-checks.sh:/vm/can-checks.sh --file tests/e2e/socketcan-vm-steps.sh:/vm/socketcan-steps.sh \
	--serial "socket,host=127.0.0.1,port=$port,reconnect=1" \
	--serial "serial,path=$pty" "$TMP/vm.sh" >"$TMP/vm.out" &
vm_pid=$!
while IFS= read -r line; do
	case $line in
	@@board-run)
		echo cont >&7
		board_ran=1
		say "board: 'cont' (its QEMU runs from here)"
		;;
	@@slcan-rc*) slcan_rc=${line#@@slcan-rc } ;;
	@@socketcan-rc*) sc_rc=${line#@@socketcan-rc } ;;
	@@board-done)
		[ -n "$arm_pid" ] || continue # (ended already)
		kill -0 "$arm_pid" 2>/dev/null || board_alive=0
		echo quit >&7 2>/dev/null
		TL_WAIT_S=5 tl_until "! kill -0 $arm_pid 2>/dev/null" || kill "$arm_pid" 2>/dev/null
		exec 7>&- # (no 'quit' again at the exit: nobody would read it)
		arm_pid=""
		say "board: 'quit' (the board's steps are done)"
		;;
	*) printf '%s\n' "$line" ;;
	esac
done <"$TMP/vm.out"
wait "$vm_pid"
rc=$?
ms=$((($(date +%s%N) - start) / 1000000))
[ "$board_ran" = 1 ] || { echo "FAIL: the VM never reached the board's steps"; rc=1; }
[ "$board_alive" = 1 ] || { echo "FAIL: the board's QEMU stopped during its steps: $(tail -n 5 "$TMP/arm.log")"; rc=1; }
tl_alive hs || { echo "FAIL: host-sim stopped during the test: $(tail -n 5 "$T/hs.out" "$T/hs.err")"; rc=1; }
# each half on a line of its own (the VM's status covers both)
if [ "$sc_rc" = 0 ]; then
	echo "PASS: host-sim on vcan0 with can-utils and feederctl in the VM (test-socketcan-vm.sh's checks, this boot)"
else
	echo "FAIL: host-sim on vcan0 in the VM (test-socketcan-vm.sh's checks: status '${sc_rc:-none}')"
	rc=1
fi
[ "$slcan_rc" = 0 ] || rc=1
if [ "$rc" -eq 0 ]; then
	echo "PASS: slcand/slcan0 in the VM to the QEMU STM32 image and to host-sim --can slcan-pty ($((ms / 1000)).$((ms % 1000 / 100)) s)"
else
	echo "FAIL: slcan in the VM (exit status $rc, the SLCAN checks' '${slcan_rc:-none}')"
fi
exit "$rc"
