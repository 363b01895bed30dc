# tests/lib/lib.sh - the shell tests' common part (POSIX sh; bash too).
#
#   . "$(dirname "$0")/../lib/lib.sh"     (from tests/<kind>/)
#
# Sourcing it: cd to the repository root, a scratch directory $T (removed
# at exit; KEEP=1 keeps it and says where), the counters and the summary,
# and every process started with tl_spawn / tl_host_sim / tl_qemu killed at
# exit. Nothing here sleeps for a fixed time: a wait polls for a file, a
# line or a process, and ends as soon as it is there (or its budget, on a
# machine as loaded as you like, is spent: TL_WAIT_S, default 120 s).
#
# Checks and the summary:
#   pass MSG / fail MSG    "PASS: MSG" / "FAIL: MSG", counted
#   ok / bad MSG           the same, quiet when it passes (tests with many
#                          small checks: `refused ...`)
#   refused ARGS...        "$B" ARGS exits 2 with nothing on stdout and one
#                          line on stderr (B: the program under test); its
#                          output stays in $T/out and $T/err for more checks
#   tl_end                 "NAME: N passed, M failed (S s)" and exit 0 if
#                          none failed (NAME: tl_name, default the script's)
# Processes:
#   tl_spawn NAME CMD...   CMD in the background, stdout in $T/NAME.out and
#                          stderr in $T/NAME.err; its pid in $T/NAME.pid
#   tl_pid NAME            that pid
#   tl_stop NAME           SIGTERM, wait; returns its exit status
#   tl_alive NAME          it still runs
# Waits (each returns 1 when the budget is spent or NAME died first):
#   tl_wait_file FILE [NAME]          until FILE exists and is not empty
#   tl_wait_line FILE REGEX [NAME]    until a line of FILE matches (grep -E)
# The feeder's clock (host-sim --can-log FILE: every frame with its feeder
# time, line by line; the node's Status every status_ms keeps it moving):
#   tl_feeder_now LOG            the feeder time of the log's last line, s
#   tl_feeder_wait LOG S [NAME]  until S more seconds of feeder time passed:
#                                a loaded machine slows host-sim's real time
#                                (it slips rather than race), so a wait in
#                                wall time would be a shorter one for it
# The simulated board and the emulated one:
#   tl_host_sim NAME [ARGS...]   host-sim --can slcan-tcp:127.0.0.1:0
#                                --port-file ... ARGS; sets PORT (also in
#                                $T/NAME.port) and CAN (the feederctl
#                                transport); 1 with the reason if it did
#                                not come up
#   tl_qemu NAME [ARGS...]       the qemu-netduinoplus2 board as `make qemu`
#                                boots it (the bootloader, the factory slot
#                                A; QEMU_BOOT, QEMU_FACTORY override them),
#                                USART1 on a port the kernel chose, the
#                                monitor on $T/NAME.mon; sets PORT and CAN
#   tl_monitor NAME CMD          a QEMU monitor command, its answer on stdout
#   tl_free_port                 a TCP port nothing listens on now (for
#                                tests that must not reach anything)

set -u
TL_ROOT=$(cd "$(dirname "$0")/../.." && pwd)
cd "$TL_ROOT" || exit 2
PY=/usr/bin/python3
TL_PY="$PY $TL_ROOT/tests/lib/testlib.py"
HS=build/host/host-sim
FC=build/host/feederctl
FM=build/host/feeder-model
: "${TL_WAIT_S:=120}"
T=$(mktemp -d "${TMPDIR:-/tmp}/$(basename "$0" .sh).XXXXXX") || exit 2
pass=0
fail=0
tl_name=$(basename "$0")
tl_t0=$(date +%s%N)

tl_cleanup() {
	for tl_f in "$T"/*.pid; do # (those a background function started too)
		[ -f "$tl_f" ] && kill "$(cat "$tl_f")" 2>/dev/null
	done
	wait 2>/dev/null
	if [ -n "${KEEP:-}" ]; then echo "kept $T"; else rm -rf "$T"; fi
}
trap tl_cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

pass() { pass=$((pass + 1)); echo "PASS: $*"; }
fail() { fail=$((fail + 1)); echo "FAIL: $*"; }
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }

refused() {
	"$B" "$@" >"$T/out" 2>"$T/err"
	tl_rc=$?
	tl_lines=$(wc -l <"$T/err")
	if [ $tl_rc -eq 2 ] && [ ! -s "$T/out" ] && [ "$tl_lines" -eq 1 ]; then ok; else
		bad "refused $* (rc=$tl_rc, stdout $(wc -c <"$T/out") bytes, stderr $tl_lines lines: $(head -c 200 "$T/err"))"
	fi
}

tl_end() {
	tl_ms=$((($(date +%s%N) - tl_t0) / 1000000))
	echo "$tl_name: $pass passed, $fail failed ($((tl_ms / 1000)).$((tl_ms % 1000 / 100)) s)"
	[ "$fail" -eq 0 ] && exit 0
	exit 1
}

tl_spawn() {
	tl_n=$1
	shift
	"$@" >"$T/$tl_n.out" 2>"$T/$tl_n.err" &
	echo $! >"$T/$tl_n.pid"
}
tl_pid() { cat "$T/$1.pid"; }
# (read, not cat: tl_until asks every 20 ms)
tl_alive() { [ -f "$T/$1.pid" ] && read -r tl_ap <"$T/$1.pid" && kill -0 "$tl_ap" 2>/dev/null; }
tl_stop() {
	[ -f "$T/$1.pid" ] || return 0
	tl_p=$(cat "$T/$1.pid")
	rm -f "$T/$1.pid"
	kill -TERM "$tl_p" 2>/dev/null
	wait "$tl_p"
}

# tl_until COND [NAME]: until the shell command COND succeeds (every
# 20 ms), for TL_WAIT_S; 1 if NAME stopped first or the budget ran out
tl_until() {
	tl_left=$((TL_WAIT_S * 50)) # (a loaded machine makes the budget longer, never shorter)
	until eval "$1"; do
		if [ -n "${2:-}" ] && ! tl_alive "$2"; then
			eval "$1" && return 0 # it did get there before it ended
			return 1
		fi
		tl_left=$((tl_left - 1))
		[ "$tl_left" -gt 0 ] || return 1
		sleep 0.02
	done
	return 0
}
tl_wait_file() { tl_until "[ -s '$1' ]" "${2:-}"; }
tl_wait_line() { tl_until "grep -Eq '$2' '$1' 2>/dev/null" "${3:-}"; }

tl_host_sim() {
	tl_n=$1
	shift
	[ -x "$HS" ] || { echo "FAIL: $HS not built (make $HS)"; return 1; }
	rm -f "$T/$tl_n.port"
	tl_spawn "$tl_n" "$HS" --can slcan-tcp:127.0.0.1:0 --port-file "$T/$tl_n.port" "$@"
	if ! tl_wait_file "$T/$tl_n.port" "$tl_n"; then
		echo "FAIL: host-sim did not start: $(cat "$T/$tl_n.out" "$T/$tl_n.err")"
		return 1
	fi
	PORT=$(cat "$T/$tl_n.port")
	CAN=slcan-tcp:127.0.0.1:$PORT
}

# The board as boards/qemu-netduinoplus2/qemu.mk's `make qemu` starts it.
QEMU_BOOT=${QEMU_BOOT:-build/qemu-netduinoplus2/boot.elf}
QEMU_FACTORY=${QEMU_FACTORY:-build/qemu-netduinoplus2/feeder-factory.bin}
tl_qemu() {
	tl_n=$1
	shift
	for f in "$QEMU_BOOT" "$QEMU_FACTORY"; do
		[ -e "$f" ] || { echo "FAIL: $f not built (make firmware BOARD=qemu-netduinoplus2)"; return 1; }
	done
	rm -f "$T/$tl_n.port" "$T/$tl_n.mon"
	tl_spawn "$tl_n" qemu-system-arm -M netduinoplus2 -nographic -kernel "$QEMU_BOOT" \
		-device "loader,file=$QEMU_FACTORY,addr=0x08020000,force-raw=on" -icount shift=3,sleep=off \
		-serial tcp:127.0.0.1:0,server,nowait,nodelay -monitor "unix:$T/$tl_n.mon,server,nowait" "$@"
	if ! tl_until "[ -S '$T/$tl_n.mon' ]" "$tl_n" ||
		! $TL_PY qemu-port "$T/$tl_n.mon" >"$T/$tl_n.port" 2>"$T/$tl_n.porterr"; then
		echo "FAIL: QEMU did not start: $(cat "$T/$tl_n.out" "$T/$tl_n.err" "$T/$tl_n.porterr" 2>/dev/null)"
		return 1
	fi
	PORT=$(cat "$T/$tl_n.port")
	CAN=slcan-tcp:127.0.0.1:$PORT
}
tl_monitor() { $TL_PY monitor "$T/$1.mon" "$2"; }
tl_free_port() { $TL_PY free-port; }

# (feeder_clock.py: a Python without testlib.py's imports or site, and a wait that
# sleeps until near its end: these run a few hundred times a test)
TL_CLOCK="$PY -I -S $TL_ROOT/tests/lib/feeder_clock.py"
tl_feeder_now() { $TL_CLOCK now "$1"; }
tl_feeder_wait() {
	if [ -n "${3:-}" ]; then
		read -r tl_fp 2>/dev/null <"$T/$3.pid" || return 1 # (stopped)
		$TL_CLOCK wait "$1" "$2" "$tl_fp"
	else
		$TL_CLOCK wait "$1" "$2"
	fi
}
