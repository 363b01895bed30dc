#!/bin/sh
# fuzz-boot.sh - run the bootloader frame handler's libFuzzer target
# (tests/protocol/fuzz_boot.c: firmware/boot/core/boot_core.c with its image sink
# on a fake board, under ASan and UBSan, with the handler's invariants).
#
#   tests/protocol/fuzz-boot.sh              short run for `make test`
#   tests/protocol/fuzz-boot.sh --seconds N  longer (`make fuzz-boot`)
#
# Seeds (written here, into build/: DeviceInfo pages, BootCommands, a whole
# signed image transfer into slot B and a Boot, refusals: another key's, a
# CRC-only and a lower counter's image; signed with the harness's board key,
# RFC 8032's TEST 1 key, by python3-cryptography), the regression inputs kept
# in tests/protocol/corpus-boot/ (each a case that once failed), and what the
# fuzzer finds stay in build/host/fuzz/; crashes go to build/host/fuzz/crash-*.
# make test runs the corpus as it has grown (build/host/fuzz/corpus-boot) with
# the seeds and the regression inputs. The regression inputs:
#   handover-then-boot-command: found by a long run of the harness before it
#     stopped at the hand-over: slot A pending; the window passes,
#     boot_prepare_run returns true (A's trial word programmed, the JUMP
#     request left); then a BootCommand Boot, whose decision rejects A (on
#     trial now) and finds nothing to run: a refused command that changed a
#     slot. The real loop never gets there (it jumps or resets once
#     boot_prepare_run returns true): a false failure. The harness now ends
#     the input at the hand-over and checks what it hands over to instead.
set -eu
cd "$(dirname "$0")/../.."
FUZZER=build/host/fuzz/fuzz_boot
[ -x "$FUZZER" ] || { echo "FAIL: $FUZZER not built (make $FUZZER; needs clang)"; exit 1; }

if [ "${1:-}" = --seconds ]; then
	limit="-max_total_time=$2"
else
	# make test's share: the seeds, the regression inputs and the corpus
	# grown so far, then mutations up to this many inputs in all (~2 000 a
	# CPU second here: about 2 CPU s; it was 50000 within 20 s of wall,
	# which a loaded machine cut to ~22 000 in 10 CPU s and a quiet one let
	# run for 20); make fuzz runs for minutes
	limit="-runs=4000 -max_total_time=10"
fi
seeds=build/host/fuzz/seeds-boot
corpus=build/host/fuzz/corpus-boot
mkdir -p "$seeds" "$corpus"
# byte 0: the slots' start (fuzz_boot.c), then 12-byte records: op, id lo, id hi, len, 8 data bytes
/usr/bin/python3 - "$seeds" <<'PY'
import hashlib, os, struct, sys, zlib
from cryptography.hazmat.primitives.asymmetric.ed25519 import Ed25519PrivateKey
from cryptography.hazmat.primitives import serialization
d = sys.argv[1]
# the harness's board key (image_build.h TB_KEY_A: RFC 8032 7.1 TEST 1) and another (TEST 2)
KEYS = [Ed25519PrivateKey.from_private_bytes(bytes.fromhex(h)) for h in (
    "9d61b19deffd5a60ba844af492ec2cc44449c5697b326919703bac031cae7f60",
    "4ccd089b28ff96da9db6c346ec114e0f5b8a319f35aba624da8cf6ed4fb8a6fb")]
def pub(k):
    return k.public_key().public_bytes(serialization.Encoding.Raw, serialization.PublicFormat.Raw)
def frame(cmd, data, node=1, op=0, flags=0):
    i = node << 5 | cmd
    return bytes([op | flags << 2, i & 0xFF, i >> 8, len(data)]) + bytes(data).ljust(8, b"\0")
def wait(us):
    return bytes([1, us & 0xFF, us >> 8 & 0xFF, us >> 16 & 0xFF]) + bytes(8)
poll = bytes([2]) + bytes(11)
def xc(op, target=0, length=0, crc=0):
    return frame(9, bytes([op | target << 4]) + struct.pack("<I", length)[:3] + struct.pack("<I", crc))
def seg(blob, s):
    return frame(10, struct.pack("<H", s) + blob[6 * s:6 * s + 6].ljust(6, b"\0"))
def image(slot, addr, length=1024, board=2, counter=0, key=0, signed=True):
    body = bytes((i * 7 + 3) & 0xFF for i in range(length - 512))
    h = bytearray(b"\xff" * 512)
    struct.pack_into("<IHHI", h, 0, 0x474D4946, 2, 512, board)
    h[12:28] = b"2.0".ljust(16, b"\0")
    struct.pack_into("<IIIII", h, 28, length, zlib.crc32(body), slot, addr, counter)
    p = pub(KEYS[key])
    h[48:56] = hashlib.sha512(p).digest()[:8]
    h[64:96] = p
    struct.pack_into("<I", h, 56, zlib.crc32(bytes(h[:56])))
    if signed:
        h[448:512] = KEYS[key].sign(bytes(h[:256]) + body)
    return bytes(h) + body
def transfer(blob):
    n = (len(blob) + 5) // 6
    return xc(1, 2, len(blob), zlib.crc32(blob)) + b"".join(seg(blob, s) for s in range(n)) + xc(2)
img_b = image(1, 0x20004000)
stay = frame(0x0E, [2])
seeds = {
    # slot A confirmed, B empty: stay, every page, a heartbeat
    "info": bytes([0x01]) + stay + b"".join(frame(0x0B, [p]) for p in range(16)) + frame(0x0B, [0x17])
            + frame(3, [1]) + frame(3, [0]) + frame(3, [4]) + poll + wait(150000) + poll,
    # the window passes: RUN
    "window": bytes([0x01]) + poll + wait(310000) + poll,
    # an update of slot B, then Boot
    "update": bytes([0x01]) + stay + transfer(img_b) + frame(0x0B, [8]) + frame(0x0E, [4]) + wait(30000) + poll,
    # refused: another board's, the wrong slot's, a broadcast transfer, bad BootCommands
    "refuse": bytes([0x21]) + transfer(image(1, 0x20004000, board=1)) + transfer(image(0, 0x20020000))
              + xc(1, 2, 1024, 0)[:0] + frame(9, bytes(8), node=0) + frame(0x0E, [0x12]) + frame(0x0E, [3])
              + frame(0x0E, [0]) + frame(0x0E, [4]) + frame(2, bytes(6)) + frame(0x0F, [0]) + frame(0x0E, [1], flags=1),
    # both slots images: B pending (on trial after a RUN)
    "pending": bytes([0x09]) + poll + wait(310000) + poll + frame(0x0B, [7]) + frame(0x0B, [8]),
    # refused: another key's (at its first block), a CRC-only one (at the commit)
    "unsigned": bytes([0x01]) + stay + transfer(image(1, 0x20004000, key=1)) + frame(0x0B, [8])
                + transfer(image(1, 0x20004000, signed=False)) + frame(0x0B, [8]) + frame(0x0E, [4]) + wait(30000) + poll,
    # the counter: A confirmed at 2, B's at 1 revoked; an upload at 1 refused, at 2 taken
    "counter": bytes([0x85]) + stay + transfer(image(1, 0x20004000, counter=1)) + frame(0x0B, [8])
               + transfer(image(1, 0x20004000, counter=2)) + frame(0x0E, [4]) + wait(30000) + poll,
    # timeout mid-transfer
    "timeout": bytes([0x01]) + stay + xc(1, 2, len(img_b), zlib.crc32(img_b)) + seg(img_b, 0) + wait(1100000)
               + poll + xc(4),
}
for name, data in seeds.items():
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)
PY
log=build/host/fuzz/fuzz-boot.log
start=$(date +%s%N)
# shellcheck disable=SC2086
if "$FUZZER" $limit -max_len=2401 -timeout=5 -print_final_stats=1 \
	-artifact_prefix=build/host/fuzz/ "$corpus" "$seeds" tests/protocol/corpus-boot >"$log" 2>&1; then
	ms=$((($(date +%s%N) - start) / 1000000))
	runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
	echo "PASS: fuzz_boot: ${runs:-?} inputs in $((ms / 1000)).$((ms % 1000 / 100)) s, no crash"
else
	tail -n 30 "$log"
	echo "FAIL: fuzz_boot found a crash (see $log and build/host/fuzz/crash-*)"
	exit 1
fi
