#!/usr/bin/python3
"""test_qemu_boot.py - the bootloader under QEMU, over the board's
SLCAN adapter on raw sockets, feederctl for the block transfer:

  1. QEMU boots the bootloader with the factory slot A (as `make qemu`): the
     application's Heartbeats come (State != 5);
  2. a system reset and BootCommand Stay within the window: CommandAck, and
     then only the bootloader's Heartbeats (State 5) for 1 s: it stays;
  3. DeviceInfo from the bootloader: mode 1, board 2, 13 pages; slot A
     CONFIRMED, not writable (QEMU's flash); slot B EMPTY, writable, the
     update's target; the version pages;
  4. refused before anything is written (slot B's first word still erased):
     an image for another board (a sealed header with board id 1), an image
     whose header CRC is wrong; refused at the commit, slot B left without a
     commit (not runnable): an image whose body is not its header's;
  5. feeder-b.bin (the same firmware linked for slot B) by feederctl upload
     --target 2: slot B PENDING, commit 2;
  6. BootCommand Boot: CommandAck, the application runs from slot B (its
     trial word programmed, the shared block's started_slot 1);
  7. a system reset: the image on trial did not confirm itself (this
     branch's application has no self-confirmation; the update-app side
     adds it), so the bootloader rejects slot B and slot A runs again
     (started_slot 0).
Every step prints what it saw; every wait is for a frame or a state (a
generous budget in wall time: QEMU's virtual clock, -icount, is what the
firmware's periods count). Exit 0 if all checks pass.
Needs build/qemu-netduinoplus2/{boot.elf,feeder-factory.bin,feeder-b.bin},
build/host/feederctl, qemu-system-arm."""
import os
import re
import socket
import struct
import subprocess
import sys
import tempfile
import threading
import time
import zlib

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "lib"))
import testlib  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
B = os.path.join(ROOT, "build", "qemu-netduinoplus2")
BOOT, FACTORY, IMG_B = (os.path.join(B, f) for f in ("boot.elf", "feeder-factory.bin", "feeder-b.bin"))
FEEDERCTL = os.path.join(ROOT, "build", "host", "feederctl")
SLOT_B = 0x20008000
SHARED = 0x2001FFC0
TIMEOUT = 60.0  # wall seconds for anything to happen (a budget: a loaded machine)

failures = 0


def check(ok, what):
    global failures
    print(("PASS: " if ok else "FAIL: ") + what)
    if not ok:
        failures += 1
    return ok


class Board:
    def __init__(self):
        self.q = testlib.QemuBoard(boot=BOOT, factory=FACTORY)
        self.port = self.q.port
        self.s = None
        self.buf = b""

    def connect(self):
        deadline = time.monotonic() + TIMEOUT
        while time.monotonic() < deadline:
            try:
                self.s = socket.create_connection(("127.0.0.1", self.port), timeout=1)
                break
            except OSError:
                time.sleep(0.05)
        self.s.settimeout(0.02)
        self.buf = b""
        # until the adapter answers V (QEMU drops bytes before USART1 is on)
        while time.monotonic() < deadline:
            self.s.sendall(b"\rV\r")
            if b"V2001\r" in self.read_raw(0.1):
                break
        self.s.sendall(b"C\rS6\rO\r")
        self.buf = b""

    def disconnect(self):
        self.s.close()
        self.s = None

    def read_raw(self, dur):
        out, end = b"", time.monotonic() + dur
        while time.monotonic() < end:
            try:
                d = self.s.recv(4096)
                if not d:
                    break
                out += d
            except socket.timeout:
                pass
        return out

    def frames(self, dur):
        """(id, bytes) of every t-line within dur seconds."""
        self.buf += self.read_raw(dur)
        *lines, self.buf = self.buf.split(b"\r")
        out = []
        for ln in lines:
            ln = ln.lstrip(b"\x07")
            try:  # a line cut by a reset (its queue is lost) is skipped
                n = int(ln[4:5], 16)
                if ln.startswith(b"t") and len(ln) == 5 + 2 * n:
                    out.append((int(ln[1:4], 16), bytes.fromhex(ln[5:].decode())))
            except ValueError:
                pass
        return out

    def send(self, ident, data):
        self.s.sendall(b"t%03X%d%s\r" % (ident, len(data), data.hex().upper().encode()))

    def wait(self, pred, what, timeout=TIMEOUT, send=None):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if send:
                send()
            for f in self.frames(0.02):
                if pred(f):
                    return f
        raise SystemExit(f"FAIL: {what}: nothing within {timeout:.0f} s\n{self.output()}")

    def monitor(self, cmd):
        return self.q.monitor(cmd)

    def word(self, addr):
        text = self.monitor(f"xp /1wx 0x{addr:x}")
        m = re.search(r"\b(?:0x)?0*%x:\s+0x([0-9a-f]{8})" % addr, text)
        if not m:
            raise SystemExit(f"FAIL: monitor xp 0x{addr:x}: {text!r}")
        return int(m.group(1), 16)

    def output(self):
        return self.q.output()

    def stop(self):
        if self.s is not None:
            self.s.close()
        self.q.stop()


HB, ACK, REJ, INFO = 0x030, 0x032, 0x031, 0x039


def is_hb(state_pred):
    return lambda f: f[0] == HB and len(f[1]) == 5 and state_pred(f[1][0])


def info(b, page):
    f = b.wait(lambda f: f[0] == INFO and f[1][0] == page, f"DeviceInfo page {page}", 5,
               send=None)
    return f[1]


def ask_info(b, page):
    b.send(0x02B, bytes([page]))
    return b.wait(lambda f: f[0] == INFO and f[1][0] == page, f"DeviceInfo page {page}", 5)[1]


def feederctl(b, *args):
    """feederctl on the adapter (the one TCP client QEMU's serial takes);
    --timeout-ms 10000: an emulated bootloader on a loaded machine may be
    silent for seconds (the silence a transfer allows stretches with it)."""
    b.disconnect()
    r = subprocess.run([FEEDERCTL, "--can", f"slcan-tcp:127.0.0.1:{b.port}", "--timeout-ms", "10000", *args],
                       capture_output=True, text=True, timeout=900)
    b.connect()
    return r


def doctored(data, board=None, header_crc_ok=True, body_flip=None):
    d = bytearray(data)
    if board is not None:
        struct.pack_into("<I", d, 8, board)
    if body_flip is not None:
        d[body_flip] ^= 0x01
    crc = zlib.crc32(bytes(d[:44]))
    struct.pack_into("<I", d, 44, crc if header_crc_ok else crc ^ 1)
    f = tempfile.NamedTemporaryFile(suffix=".bin", delete=False)
    f.write(d)
    f.close()
    return f.name


def main():
    for f in (BOOT, FACTORY, IMG_B, FEEDERCTL):
        if not os.path.exists(f):
            print(f"FAIL: {f} not built (make firmware BOARD=qemu-netduinoplus2; make)")
            return 1
    b = Board()
    try:
        b.connect()
        # 1. through the bootloader to slot A
        f = b.wait(is_hb(lambda s: s != 5), "the application's Heartbeat")
        check(True, f"1. booted through the bootloader: the application's Heartbeat (State {f[1][0]})")
        check(b.word(SHARED + 8) == 0, "1. the shared block: started slot A (0)")

        # 2. a reset, BootCommand Stay in the window (sent from before the
        # reset on: the application refuses it, UnknownCommand)
        stop = threading.Event()

        def spam():
            while not stop.is_set():
                b.send(0x02E, b"\x02")
                time.sleep(0.005)
        th = threading.Thread(target=spam)
        th.start()
        try:
            time.sleep(0.05)
            b.monitor("system_reset")
            t = time.monotonic()
            b.wait(lambda f: f[0] == ACK and f[1] == b"\x0e", "CommandAck of BootCommand Stay")
        finally:
            stop.set()
            th.join()
        print(f"  BootCommand Stay acknowledged {time.monotonic() - t:.2f} s wall after the reset")
        # 10 Heartbeats, 1 s of the board's time (its window is 0.3 s)
        seen, end = [], time.monotonic() + TIMEOUT
        while len(seen) < 10 and time.monotonic() < end:
            seen += [f[1][0] for f in b.frames(0.1) if f[0] == HB]
        check(len(seen) >= 10 and all(s == 5 for s in seen),
              f"2. it stays: {len(seen)} Heartbeats (1 s of the board's time, its window 0.3 s), all State 5 "
              f"(the bootloader)")

        # 3. DeviceInfo
        p0 = ask_info(b, 0)
        check(p0[1:5] == b"\0\0\0\0" and p0[5] == 13 and p0[6] == 2 and p0[7] == 1,
              f"3. Identity: tick 0, 13 pages, board 2, mode 1 (bootloader): {p0.hex()}")
        ver = (ask_info(b, 1)[1:] + ask_info(b, 2)[1:]).rstrip(b"\0").decode()
        brd = (ask_info(b, 3)[1:] + ask_info(b, 4)[1:]).rstrip(b"\0").decode()
        check(brd == "qemu-netduinop", f"3. board name pages: '{brd}', bootloader version '{ver}'")
        a, bb = ask_info(b, 7), ask_info(b, 8)
        check(a[1] == 4, f"3. slot A: CONFIRMED, not writable, not the target (flags 0x{a[1]:02x}), "
              f"commit {a[6] | a[7] << 8}, body CRC 0x{struct.unpack_from('<I', a, 2)[0]:08x}")
        check(bb[1] == (0 | 0x10 | 0x20), f"3. slot B: EMPTY, writable, the target (flags 0x{bb[1]:02x})")
        va = (ask_info(b, 9)[1:] + ask_info(b, 10)[1:]).rstrip(b"\0").decode()
        check(va == ver, f"3. slot A's version page: '{va}'")
        for p in (5, 6, 13):
            b.send(0x02B, bytes([p]))
            r = b.wait(lambda f: f[0] == REJ and f[1][0] == 0x0B, f"the reject of page {p}", 5)
            check(r[1][1] == 1, f"3. DeviceInfo page {p}: OutOfRange ({r[1][1]})")
        b.send(0x022, bytes(6))  # SetDrive: the application's
        r = b.wait(lambda f: f[0] == REJ and f[1][0] == 0x02, "SetDrive's reject", 5)
        check(r[1][1] == 3, f"3. SetDrive in the bootloader: WrongState ({r[1][1]})")

        # 4. refusals
        data = open(IMG_B, "rb").read()
        check(b.word(SLOT_B) == 0xFFFFFFFF, "4. slot B erased (QEMU's zeroed SRAM erased at the cold start)")
        for name, path in (("an image for another board (board id 1)", doctored(data, board=1)),
                           ("an image with a wrong header CRC", doctored(data, header_crc_ok=False))):
            r = feederctl(b, "upload", path, "--target", "2")
            os.unlink(path)
            out = (r.stdout + r.stderr).strip().splitlines()
            check(r.returncode == 1 and b.word(SLOT_B) == 0xFFFFFFFF,
                  f"4. {name}: refused (exit {r.returncode}: {out[-1] if out else ''}), nothing written")
        path = doctored(data, body_flip=len(data) - 8)
        r = feederctl(b, "upload", path, "--target", "2")
        os.unlink(path)
        out = (r.stdout + r.stderr).strip().splitlines()
        bb = ask_info(b, 8)
        check(r.returncode == 1 and bb[1] & 7 == 1 and b.word(SLOT_B + 256) == 0xFFFFFFFF,
              f"4. a body that is not its header's: refused at the commit (exit {r.returncode}: "
              f"{out[-1] if out else ''}); slot B INVALID (state {bb[1] & 7}), no commit word")

        # 5. the image for slot B
        t = time.monotonic()
        r = feederctl(b, "upload", IMG_B, "--target", "2")
        dt = time.monotonic() - t
        out = (r.stdout + r.stderr).strip().splitlines()
        check(r.returncode == 0, f"5. feederctl upload feeder-b.bin --target 2: exit {r.returncode} "
              f"({len(data)} bytes, {dt:.1f} s wall): {out[-1] if out else ''}")
        bb = ask_info(b, 8)
        check(bb[1] & 7 == 2 and bb[6] == 2, f"5. slot B PENDING (state {bb[1] & 7}), commit {bb[6]}")

        # 6. Boot
        b.send(0x02E, b"\x04")
        b.wait(lambda f: f[0] == ACK and f[1] == b"\x0e", "CommandAck of BootCommand Boot")
        f = b.wait(is_hb(lambda s: s != 5), "the application's Heartbeat after Boot")
        check(b.word(SLOT_B + 264) == 0x4C414954 and b.word(SHARED + 8) == 1,
              f"6. BootCommand Boot: the application runs (State {f[1][0]}) from slot B on trial "
              f"(trial word 0x{b.word(SLOT_B + 264):08x}, started slot {b.word(SHARED + 8)})")

        # 7. reset: not confirmed -> rejected, A again
        b.monitor("system_reset")
        b.wait(is_hb(lambda s: s == 5), "the bootloader's Heartbeat after the reset")
        f = b.wait(is_hb(lambda s: s != 5), "the application's Heartbeat after the reset")
        check(b.word(SLOT_B + 272) == 0x544A4552 and b.word(SHARED + 8) == 0,
              f"7. after a reset: slot B (on trial, never confirmed) rejected (0x{b.word(SLOT_B + 272):08x}), "
              f"slot A runs again (started slot {b.word(SHARED + 8)}, State {f[1][0]})")
    finally:
        b.stop()
    print(("PASS" if failures == 0 else f"FAIL ({failures})") + ": test_qemu_boot")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
