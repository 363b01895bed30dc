#!/usr/bin/env python3
"""mkupdate.py - an update file (firmware/boot/common/update_file.h) for tests: two
images of a random body, each linked (in its header) for its slot, signed.

  mkupdate.py OUT --board ID --version V --addr-a A --addr-b B [--body N]
              [--seed S] [--only-slot K] [--corrupt-crc] [--commit-word]
              [--counter C] [--key KEY.pem] [--unsigned]

host-sim runs nothing from its slots, so the body is random bytes; the
header is the real format (hal/hal_image.h, format 2) and the image is
signed (Ed25519, by python3-cryptography: an implementation independent of
the firmware's and of mkimage's OpenSSL) with --key, by default the build's
development key (build/keys/dev-ed25519.pem), which host-sim is built to
trust; --counter is its security counter (0); --unsigned leaves the
signature erased (a CRC-only image that names the key: the forgery a node
must refuse at the commit). --corrupt-crc flips one body
byte after the file's CRC was computed; --commit-word leaves a programmed
commit word in the image (a file lying about its state); --only-slot K
writes one image only; --bad-header-crc breaks slot images' header_crc and
fixes the file CRC (the file is whole, its image is not); --raw writes the
image of --only-slot alone, for `feederctl upload --target 2` (no host-side
checks: the node's own refusals)."""
import argparse, hashlib, os, random, struct, zlib

from cryptography.hazmat.primitives import serialization

HDR = 512
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def image(board, version, slot, addr, body, commit_word, bad_hcrc, counter, key, signed):
    length = HDR + len(body)
    v = version.encode()[:15].ljust(16, b"\0")
    h = bytearray(struct.pack("<IHHI16sIIIII", 0x474D4946, 2, HDR, board, v, length, zlib.crc32(body), slot, addr,
                              counter))
    blk = bytearray(b"\xff" * HDR)
    blk[:len(h)] = h
    if key is not None:
        pub = key.public_key().public_bytes(serialization.Encoding.Raw, serialization.PublicFormat.Raw)
        blk[48:56] = hashlib.sha512(pub).digest()[:8]
        blk[64:96] = pub
    blk[56:60] = struct.pack("<I", zlib.crc32(bytes(blk[:56])) ^ (1 if bad_hcrc else 0))
    if signed:
        blk[448:512] = key.sign(bytes(blk[:256]) + body)
    if commit_word:
        blk[256:264] = struct.pack("<II", 1, 0xFFFFFFFE)
    return bytes(blk) + body


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--board", type=int, required=True)
    ap.add_argument("--version", required=True)
    ap.add_argument("--addr-a", type=lambda x: int(x, 0), required=True)
    ap.add_argument("--addr-b", type=lambda x: int(x, 0), required=True)
    ap.add_argument("--body", type=int, default=32768 - HDR)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--only-slot", type=int)
    ap.add_argument("--corrupt-crc", action="store_true")
    ap.add_argument("--commit-word", action="store_true")
    ap.add_argument("--bad-header-crc", action="store_true")
    ap.add_argument("--raw", action="store_true", help="the image of --only-slot alone (feederctl upload --target 2)")
    ap.add_argument("--counter", type=int, default=0)
    ap.add_argument("--key", default=os.path.join(ROOT, "build", "keys", "dev-ed25519.pem"))
    ap.add_argument("--unsigned", action="store_true")
    a = ap.parse_args()
    key = serialization.load_pem_private_key(open(a.key, "rb").read(), password=None)
    rnd = random.Random(a.seed)
    body = bytes(rnd.getrandbits(8) for _ in range(a.body - a.body % 4))
    slots = [0, 1] if a.only_slot is None else [a.only_slot]
    imgs = [image(a.board, a.version, s, (a.addr_a, a.addr_b)[s], body, a.commit_word, a.bad_header_crc, a.counter, key,
                  not a.unsigned) for s in slots]
    if a.raw:
        open(a.out, "wb").write(imgs[0])
        return
    head = b"FDRUPD1\0" + struct.pack("<II", a.board, len(imgs))
    off = len(head) + 16 * len(imgs)
    table, data = b"", b""
    for s, im in zip(slots, imgs):
        table += struct.pack("<IIII", s, off + len(data), len(im), 0)
        data += im
    f = bytearray(head + table + data)
    f += struct.pack("<I", zlib.crc32(f))
    if a.corrupt_crc:
        f[off + HDR + 10] ^= 0x40
    open(a.out, "wb").write(f)


main()
