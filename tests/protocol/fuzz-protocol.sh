#!/bin/sh
# fuzz-protocol.sh - run the frame handler's libFuzzer target
# (tests/protocol/fuzz_protocol.c: the firmware on host-sim's HAL, under
# ASan and UBSan, with the handler's invariants).
#
#   tests/protocol/fuzz-protocol.sh              short run for `make test`
#   tests/protocol/fuzz-protocol.sh --seconds N  longer (`make fuzz-protocol`)
#
# Seeds (written here, into build/: a command session at 150 V / 250 Hz,
# parameters, a timeout, bus-off) and what the fuzzer finds stay in
# build/host/fuzz/; crashes go to build/host/fuzz/crash-*.
set -eu
cd "$(dirname "$0")/../.."
FUZZER=build/host/fuzz/fuzz_protocol
[ -x "$FUZZER" ] || { echo "FAIL: $FUZZER not built (make $FUZZER; needs clang)"; exit 1; }

if [ "${1:-}" = --seconds ]; then
	limit="-max_total_time=$2"
else
	# make test's share: the seeds, the regression inputs and the corpus
	# grown so far, then mutations up to this many inputs in all (~4 000 a
	# CPU second here: about 2 CPU s; it was 50000 within 20 s of wall,
	# which a loaded machine cut to ~22 000 in 10 CPU s and a quiet one let
	# run for 20); make fuzz runs for minutes
	limit="-runs=8000 -max_total_time=10"
fi
seeds=build/host/fuzz/seeds-protocol
corpus=build/host/fuzz/corpus-protocol
mkdir -p "$seeds" "$corpus"
# 12-byte records (see fuzz_protocol.c): op, id lo, id hi, len, 8 data bytes
/usr/bin/python3 - "$seeds" <<'PY'
import os, struct, sys, zlib
d = sys.argv[1]
def frame(cmd, data, node=1, op=0, flags=0):
    i = node << 5 | cmd
    return bytes([op | flags << 2, i & 0xFF, i >> 8, len(data)]) + bytes(data).ljust(8, b"\0")
def ticks(n):
    return bytes([2, n - 1, 0, 0]) + bytes(8)
def jump(t):
    return bytes([0x82, t & 0xFF, t >> 8 & 0xFF, t >> 16 & 0xFF]) + bytes(8)
def can(state, boff=0, brk=0):
    return bytes([3, state, boff, brk]) + bytes(8)
sd = frame(2, struct.pack("<HHH", 1500, 25000, 0))
# the block transfer: TransferControl (op, target, length, crc), TransferData (segment, 6 bytes)
def xc(op, target=0, length=0, crc=0):
    return frame(9, bytes([op | target << 4]) + struct.pack("<I", length)[:3] + struct.pack("<I", crc))
def seg(blob, s):
    return frame(10, struct.pack("<H", s) + blob[6 * s:6 * s + 6].ljust(6, b"\0"))
run = frame(1, [1])
seeds = {
    "session": sd + run + ticks(64) * 4 + frame(3, [3]) + frame(4, [5]) + frame(1, [0]) + ticks(64),
    "params": frame(5, b"\x0b" + struct.pack("<i", 100000)) + sd + run + ticks(64) * 2 + frame(5, b"\x07" + struct.pack("<i", 24000))
              + frame(6, [1]) + frame(6, [2]) + frame(1, [0]) + ticks(64) * 3 + frame(6, [1]) + frame(6, [2]),
    "timeout": sd + run + ticks(64) + jump(40000) + ticks(8) + frame(1, [6]) + frame(3, [1]),
    "busoff": sd + run + can(3, 1) + jump(4000) + can(0) + frame(3, [1]) + can(4) + frame(4, [2]),
    "fault": sd + run + ticks(16) + can(0, 0, 1) + ticks(8) + frame(1, [4]) + can(0) + frame(1, [6]) + frame(1, [1]),
    "queue": b"".join(frame(4, [i], op=1) for i in range(20)) + frame(2, b"\x01", node=0) + frame(0x13, bytes(8)),
    "diag": sd + run + ticks(64) + b"".join(frame(7, [p]) for p in range(6)) + frame(7, [0x10]) + frame(7, [0, 0])
            + frame(0x15, bytes(8)),
    # the identification sweep: defaults, a narrow one stopped, one timed out, a bad one
    "sweep": frame(8, bytes(8)) + ticks(64) * 8 + frame(8, bytes(8)) + frame(2, bytes(6)) + frame(3, [0])
             + frame(1, [0]) + ticks(64) * 4 + frame(8, struct.pack("<HHHBB", 30000, 31000, 500, 5, 40))
             + ticks(64) * 4 + jump(80000) + ticks(64) + frame(8, struct.pack("<HHHBB", 31000, 30000, 0, 0, 0)),
    "transfer": (lambda blob: xc(1, 14, len(blob), zlib.crc32(blob))
                 + b"".join(seg(blob, s) for s in range(17) if s != 13)
                 + b"".join(seg(blob, s) for s in (13, 14, 3, 15, 16))
                 + xc(4) + xc(2) + xc(1, 14, 10) + jump(41000) + xc(4) + xc(3)
                 + xc(1, 14, 7) + seg(bytes(7), 1) + xc(2) + xc(1, 14, 30, 1) + xc(3) + xc(1, 13, 5) + xc(2)
                 + frame(9, [2]) + xc(1, 14, 12) + seg(bytes(12), 0) + seg(bytes(12), 1) + xc(2))(bytes(range(100))),
    # the closed loop (SetSpeed 0x0C, SetAmplitude 0x0D) started, changed, left by SetDrive
    "closedloop": frame(0x0C, struct.pack("<HHH", 1000, 25000, 0)) + run + ticks(64) * 8
                  + frame(0x0D, struct.pack("<HHH", 2000, 25000, 200)) + ticks(64) * 4
                  + frame(0x0C, struct.pack("<HHH", 0, 25000, 0)) + frame(0x0C, struct.pack("<HHH", 60000, 25000, 0))
                  + sd + ticks(64) + frame(0x0C, struct.pack("<HHH", 1000, 31500, 0)) + frame(1, [0]) + ticks(64),
    # coefficient sets: InfoRequest pages, ConfigCommand 3/4 idle and running
    "info": b"".join(frame(0x0B, [p]) for p in range(8)) + frame(0x0B, [0x10]) + frame(6, [3]) + frame(6, [4])
            + sd + run + ticks(64) + frame(6, [3]) + frame(6, [4]) + frame(0x0B, [5]) + frame(0x19, bytes(8)),
    "bad": frame(2, bytes(5)) + frame(1, [0xFF]) + frame(7, [1]) + frame(2, bytes(6), flags=1) + frame(2, bytes(6), flags=2),
}
for name, data in seeds.items():
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)
PY
log=build/host/fuzz/fuzz-protocol.log
start=$(date +%s%N)
# shellcheck disable=SC2086
if "$FUZZER" $limit -max_len=1152 -timeout=5 -print_final_stats=1 \
	-artifact_prefix=build/host/fuzz/ "$corpus" "$seeds" >"$log" 2>&1; then
	ms=$((($(date +%s%N) - start) / 1000000))
	runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
	echo "PASS: fuzz_protocol: ${runs:-?} inputs in $((ms / 1000)).$((ms % 1000 / 100)) s, no crash"
else
	tail -n 30 "$log"
	echo "FAIL: fuzz_protocol found a crash (see $log and build/host/fuzz/crash-*)"
	exit 1
fi
