#!/bin/sh
# fuzz-ed25519.sh - run the verifier's differential libFuzzer target
# (tests/crypto/fuzz_ed25519.c: firmware/base/ed25519.c against libsodium,
# under ASan and UBSan).
#
#   tests/crypto/fuzz-ed25519.sh              short run for `make test`
#   tests/crypto/fuzz-ed25519.sh --seconds N  longer (`make fuzz-ed25519`)
#
# Seeds (written here, into build/: RFC 8032's vectors as raw inputs, and a
# made signature for each mutation the harness knows) and what the fuzzer
# finds stay in build/host/fuzz/; crashes go to build/host/fuzz/crash-*.
set -eu
cd "$(dirname "$0")/../.."
FUZZER=build/host/fuzz/fuzz_ed25519
[ -x "$FUZZER" ] || { echo "FAIL: $FUZZER not built (make $FUZZER; needs clang, libsodium-dev)"; exit 1; }

if [ "${1:-}" = --seconds ]; then
	limit="-max_total_time=$2"
else
	limit="-runs=2500 -max_total_time=10"
fi
seeds=build/host/fuzz/seeds-ed25519
corpus=build/host/fuzz/corpus-ed25519
mkdir -p "$seeds" "$corpus"
/usr/bin/python3 - "$seeds" <<'PY'
import os, sys
d = sys.argv[1]
# RFC 8032 7.1 TEST 1, 2, 3, SHA(abc): (key, message, signature)
rfc = [
    ("d75a980182b10ab7d54bfed3c964073a0ee172f3daa62325af021a68f707511a", "",
     "e5564300c360ac729086e2cc806e828a84877f1eb8e5d974d873e065224901555fb8821590a33bacc61e39701cf9b46bd25bf5f0595bbe2"
     "4655141438e7a100b"),
    ("3d4017c3e843895a92b70aa74d1b7ebc9c982ccf2ec4968cc0cd55f12af4660c", "72",
     "92a009a9f0d4cab8720e820b5f642540a2b27b5416503f8fb3762223ebdb69da085ac1e43e15996e458f3613d0f11d8c387b2eaeb4302ae"
     "eb00d291612bb0c00"),
    ("fc51cd8e6218a1a38da47ed00230f0580816ed13ba3303ac5deb911548908025", "af82",
     "6291d657deec24024827e69c3abe01a30ce548a284743a445e3680d7db5ac3ac18ff9b538d16f290ae67f760984dc6594a7c15e9716ed28"
     "dc027beceea1ec40a"),
    ("ec172b93ad5e563bf4932c70e1245034c35467ef2efd4d64ebf819683467e2bf",
     "ddaf35a193617abacc417349ae20413112e6fa4e89a97ea20a9eeee64b55d39a2192992a274fc1a836ba3c23a3feebbd454d4423643ce8"
     "0e2a9ac94fa54ca49f",
     "dc2a4459e7369633a52b1bf277839a00201009a3efbf3ecb69bea2186c26b58909351fc9ac90b3ecfdfbc7c66431e0303dca179c138ac17a"
     "d9bef1177331a704"),
]
for n, (pub, msg, sig) in enumerate(rfc):
    raw = bytes([0, n * 37]) + bytes.fromhex(sig) + bytes.fromhex(pub) + bytes.fromhex(msg)
    open(os.path.join(d, f"rfc-{n}"), "wb").write(raw)
# made signatures, one per mutation kind, a few message lengths
for kind in range(8):
    for length in (0, 1, 64, 200):
        seed = bytes((kind * 31 + i * 7 + length) & 0xFF for i in range(32))
        how = bytes([kind * 3 + 1, length & 0xFF, 5, 9])
        body = bytes((i * 13 + kind) & 0xFF for i in range(length))
        open(os.path.join(d, f"made-{kind}-{length}"), "wb").write(bytes([1 + 2 * kind, length]) + seed + how + body)
PY
log=build/host/fuzz/fuzz-ed25519.log
start=$(date +%s%N)
# shellcheck disable=SC2086
if "$FUZZER" $limit -max_len=600 -timeout=10 -print_final_stats=1 \
	-artifact_prefix=build/host/fuzz/ "$corpus" "$seeds" >"$log" 2>&1; then
	ms=$((($(date +%s%N) - start) / 1000000))
	runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log")
	echo "PASS: fuzz_ed25519: ${runs:-?} inputs in $((ms / 1000)).$((ms % 1000 / 100)) s, verdicts as libsodium's, no crash"
else
	tail -n 30 "$log"
	echo "FAIL: fuzz_ed25519 found a disagreement or a crash (see $log and build/host/fuzz/crash-*)"
	exit 1
fi
