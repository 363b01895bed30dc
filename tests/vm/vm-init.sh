#!/bin/sh
# vm-init.sh - PID 1 of the test VM booted by tests/vm/run-in-vm.sh.
#
# Runs under busybox sh from the initramfs. It prepares a minimal system
# (proc, sys, devtmpfs, tmp), loads the CAN modules, creates vcan0, runs the
# user's script and reports its exit status to the host, then stops the VM.
#
# Serial ports (wired up by run-in-vm.sh):
#   ttyS0  kernel console + harness messages  -> log file on the host
#   ttyS1  script stdout                      -> run-in-vm.sh stdout
#   ttyS2  script stderr                      -> run-in-vm.sh stderr
#
# Exit status channel: the status is written to the isa-debug-exit port 0xf4
# through /dev/port (qemu then exits with (value << 1) | 1). It is also
# printed as "run-in-vm: exit-status=N" on the console so that the host can
# tell a real status from a qemu failure (which also exits 1) and can recover
# statuses above 127, which the 7-bit debug-exit value cannot carry.

PATH=/bin:/sbin:/usr/bin:/usr/sbin
export PATH

# The initramfs has no /dev/console node (it is built without root rights),
# so PID 1 starts without stdin/stdout/stderr: mount devtmpfs first.
/bin/busybox mount -t devtmpfs devtmpfs /dev
exec </dev/console >/dev/console 2>&1

# Wait until every byte written to a serial port has left the (emulated)
# UART: busybox stty applies settings with tcsetattr(TCSADRAIN). Without
# this the tail of the output can be lost when qemu exits.
drain() {
	for tty in /dev/ttyS0 /dev/ttyS1 /dev/ttyS2; do
		stty -F "$tty" raw -echo 2>/dev/null
	done
}

# Report status $1 to the host and stop the VM; never returns.
finish() {
	rc=$1
	echo "run-in-vm: exit-status=$rc"
	drain
	port=$rc
	[ "$port" -gt 127 ] && port=127
	# Write one byte with value $port to I/O port 0xf4 (= 244).
	# shellcheck disable=SC2059
	printf "\\$(printf '%03o' "$port")" |
		dd of=/dev/port bs=1 seek=244 count=1 conv=notrunc 2>/dev/null
	# Fallback if the debug-exit device is missing: plain ACPI power-off
	# (qemu then exits 0 and the host relies on the console line above).
	poweroff -f
	sleep 10
}

# Harness failure before the script ran: tell the user (on the script's
# stderr channel, which the host shows) and exit with 125.
setup_failed() {
	echo "run-in-vm: VM setup failed: $*" >/dev/ttyS2
	echo "run-in-vm: VM setup failed: $*"
	finish 125
}

mount -t proc proc /proc || setup_failed "mount /proc"
mount -t sysfs sysfs /sys || setup_failed "mount /sys"
mount -t tmpfs -o mode=1777 tmpfs /tmp || setup_failed "mount /tmp"
mkdir -p /dev/shm /dev/pts
mount -t tmpfs -o mode=1777 tmpfs /dev/shm
ln -sf /proc/self/fd /dev/fd
ln -sf /proc/self/fd/0 /dev/stdin
ln -sf /proc/self/fd/1 /dev/stdout
ln -sf /proc/self/fd/2 /dev/stderr

# Output channels: raw mode, so that "\n" is not turned into "\r\n".
stty -F /dev/ttyS1 raw -echo || setup_failed "no /dev/ttyS1 (script stdout)"
stty -F /dev/ttyS2 raw -echo || setup_failed "no /dev/ttyS2 (script stderr)"

# Kernel modules, in dependency order (computed by run-in-vm.sh from the
# modules' "depends=" field).
while read -r mod; do
	[ -n "$mod" ] || continue
	insmod "/lib/modules/$mod.ko" || setup_failed "insmod $mod"
done </etc/vm-modules

ip link set lo up
ip link add dev vcan0 type vcan || setup_failed "ip link add vcan0"
ip link set vcan0 up || setup_failed "ip link set vcan0 up"

hostname vm
HOME=/tmp
export HOME
cd /tmp || setup_failed "cd /tmp"

# The VM's speed against the host's (run-in-vm.sh timed the same loop in
# /vm/host-calib-ms): VM_SLOWDOWN, a whole factor >= 1, for the scripts to
# scale their waits with, so a slow machine gives a slower pass, not a
# timeout. /proc/uptime counts in 10 ms, fine for a loop of ~1 s here.
# The loop: shell arithmetic, then floating point (busybox awk: doubles),
# which TCG emulates far more slowly than integer work (host-sim is mostly
# floating point). No single quotes in it: run-in-vm.sh extracts it.
CALIB_LOOP='i=0; while [ $i -lt 15000 ]; do i=$((i + 1)); done; busybox awk "BEGIN { x = 1; for (i = 0; i < 50000; i++) x = x * 1.0000001 + i / 3.7; if (x < 0) print x }"'
uptime_cs() { read -r up _ </proc/uptime; echo "${up%.*}${up#*.}"; }
c0=$(uptime_cs)
sh -c "$CALIB_LOOP"
vm_ms=$((($(uptime_cs) - c0) * 10))
host_ms=$(cat /vm/host-calib-ms 2>/dev/null || echo 0)
VM_SLOWDOWN=1
if [ "$host_ms" -gt 0 ]; then VM_SLOWDOWN=$(((vm_ms + host_ms - 1) / host_ms)); fi
[ "$VM_SLOWDOWN" -ge 1 ] || VM_SLOWDOWN=1
export VM_SLOWDOWN
echo "run-in-vm: VM_SLOWDOWN=$VM_SLOWDOWN (calibration loop: $vm_ms ms in the VM, $host_ms ms on the host)"

sh /vm/script.sh </dev/null >/dev/ttyS1 2>/dev/ttyS2
finish $?
