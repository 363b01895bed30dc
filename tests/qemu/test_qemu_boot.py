#!/usr/bin/python3
"""test_qemu_boot.py - the bootloader under QEMU, over the board's
SLCAN adapter on raw sockets, feederctl for the block transfer:

  1. QEMU boots the bootloader with the factory slot A (as `make qemu`): the
     application's Heartbeats come (State != 5);
  2. a system reset and BootCommand Stay within the window: CommandAck, and
     then only the bootloader's Heartbeats (State 5) for 1 s: it stays;
  3. DeviceInfo from the bootloader: mode 1, board 2, 15 pages; slot A
     CONFIRMED and writable (RAM with flash semantics), not the target;
     slot B EMPTY, writable, the update's target; the version pages;
  4. refused before anything is written (slot B's first word still erased):
     an image for another board (a sealed header with board id 1), an image
     whose header CRC is wrong, an image whose key id is not the board's
     (signed by another key); refused at the commit, slot B left without a
     commit (not runnable): a CRC-only image (every CRC right, the
     signature erased; the review's forgery, cut to its header and vectors);
  5. feeder-b.bin of a test build that hangs before its own watchdog start
     (FW_TEST_STALL_BEFORE_WATCHDOG, signed by the build's key) by feederctl
     upload --target 2: slot B PENDING, commit 2;
  6. BootCommand Boot: CommandAck, the bootloader checks the signature and
     starts slot B on trial (its trial word programmed, the shared block's
     started_slot 1) with the (emulated) watchdog running: started by the
     bootloader before the jump, counted by the image's board code;
  7. the image hangs before it would start its own watchdog: the one the
     bootloader started resets the board (no reset from the host), the
     bootloader rejects slot B and slot A runs again (started_slot 0).
     Without the watchdog started before the jump the board hung here.
Every step prints what it saw; every wait is for a frame or a state (a
generous budget in wall time: QEMU's virtual clock, -icount, is what the
firmware's periods count). Exit 0 if all checks pass.
Needs build/qemu-netduinoplus2/{boot.elf,feeder-factory.bin},
build/host/feederctl, qemu-system-arm; builds build/qemu-wdg/feeder-b.bin
(the hanging test build) if it is missing."""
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
BOOT, FACTORY = (os.path.join(B, f) for f in ("boot.elf", "feeder-factory.bin"))
WDG = os.path.join(ROOT, "build", "qemu-wdg")
IMG_B = os.path.join(WDG, "feeder-b.bin")
FEEDERCTL = os.path.join(ROOT, "build", "host", "feederctl")
SLOT_B = 0x20004000
SHARED = 0x2001FFC0
IWDG = 0x2001FF40  # the emulated watchdog's block (qemu_board.h): magic "IWDG" while it runs
TIMEOUT = 60.0  # wall seconds for anything to happen (a budget: a loaded machine)

failures = 0


def check(ok, what):
    global failures
    print(("PASS: " if ok else "FAIL: ") + what)
    if not ok:
        failures += 1
    return ok


class Board:
    def __init__(self, extra=()):
        self.q = testlib.QemuBoard(boot=BOOT, factory=FACTORY, extra=extra)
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
    --timeout-ms 20000: an emulated bootloader on a loaded machine may be
    silent for seconds (the silence a transfer allows stretches with it):
    under -icount a loaded machine (a load of 25 here) slows QEMU's virtual
    time, and a window's TransferAck took longer than 5 s."""
    b.disconnect()
    r = subprocess.run([FEEDERCTL, "--can", f"slcan-tcp:127.0.0.1:{b.port}", "--timeout-ms", "20000", *args],
                       capture_output=True, text=True, timeout=1200)
    b.connect()
    return r


def doctored(data, board=None, header_crc_ok=True, body_flip=None, key_id=None, unsigned=False, length=None):
    """A copy of an image (hal_image.h, format 2) with a field changed and
    its header CRC (bytes 0..55, at 56) made right again, or wrong; length:
    cut to that many bytes, the body CRC made right for them."""
    d = bytearray(data if length is None else data[:length])
    if length is not None:
        struct.pack_into("<II", d, 28, length, zlib.crc32(bytes(d[512:])))
    if board is not None:
        struct.pack_into("<I", d, 8, board)
    if body_flip is not None:
        d[body_flip] ^= 0x01
    if key_id is not None:
        d[48:56] = key_id
    if unsigned:
        d[448:512] = b"\xff" * 64
    crc = zlib.crc32(bytes(d[:56]))
    struct.pack_into("<I", d, 56, crc if header_crc_ok else crc ^ 1)
    f = tempfile.NamedTemporaryFile(suffix=".bin", delete=False)
    f.write(d)
    f.close()
    return f.name


def main():
    if not os.path.exists(IMG_B):
        subprocess.run(["make", "-s", "-C", ROOT, "BOARD=qemu-netduinoplus2", "FW_OUT=" + WDG, "VERSION=0.0.1-wdg",
                        "FW_EXTRA_CFLAGS=-DFW_TEST_STALL_BEFORE_WATCHDOG", IMG_B], stdout=subprocess.DEVNULL)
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
        check(p0[1:5] == b"\0\0\0\0" and p0[5] == 15 and p0[6] == 2 and p0[7] == 1,
              f"3. Identity: tick 0, 15 pages, board 2, mode 1 (bootloader): {p0.hex()}")
        k13, k14 = ask_info(b, 13), ask_info(b, 14)
        kid = (k13[1:8] + k14[1:2]).hex()
        check(k14[6] == 1 and kid != "00" * 8 and k14[7] == 0,
              f"3. the key and security pages: key id {kid}, key present {k14[6]}, "
              f"security counter {struct.unpack_from('<I', k14, 2)[0]}")
        ver = (ask_info(b, 1)[1:] + ask_info(b, 2)[1:]).rstrip(b"\0").decode()
        brd = (ask_info(b, 3)[1:] + ask_info(b, 4)[1:]).rstrip(b"\0").decode()
        check(brd == "qemu-netduinop", f"3. board name pages: '{brd}', bootloader version '{ver}'")
        a, bb = ask_info(b, 7), ask_info(b, 8)
        check(a[1] == 4 | 0x10, f"3. slot A: CONFIRMED, writable, not the target (flags 0x{a[1]:02x}), "
              f"commit {a[6] | a[7] << 8}, body CRC 0x{struct.unpack_from('<I', a, 2)[0]:08x}")
        check(bb[1] == (0 | 0x10 | 0x20), f"3. slot B: EMPTY, writable, the target (flags 0x{bb[1]:02x})")
        va = (ask_info(b, 9)[1:] + ask_info(b, 10)[1:]).rstrip(b"\0").decode()
        check(va == ver, f"3. slot A's version page: '{va}'")
        for p in (5, 6, 15):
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
                           ("an image with a wrong header CRC", doctored(data, header_crc_ok=False)),
                           ("an image signed by another key (its key id)", doctored(data, key_id=b"\x5a" * 8))):
            r = feederctl(b, "upload", path, "--target", "2")
            os.unlink(path)
            out = (r.stdout + r.stderr).strip().splitlines()
            check(r.returncode == 1 and b.word(SLOT_B) == 0xFFFFFFFF,
                  f"4. {name}: refused (exit {r.returncode}: {out[-1] if out else ''}), nothing written")
        # (the header and the vectors only: the writer's commit check is the
        # same for any length, and 520 bytes go in a second)
        path = doctored(data, unsigned=True, length=520)
        r = feederctl(b, "upload", path, "--target", "2")
        os.unlink(path)
        out = (r.stdout + r.stderr).strip().splitlines()
        bb = ask_info(b, 8)
        check(r.returncode == 1 and bb[1] & 7 == 1 and b.word(SLOT_B + 256) == 0xFFFFFFFF,
              f"4. a CRC-only image (the signature erased): refused at the commit (exit {r.returncode}: "
              f"{out[-1] if out else ''}); slot B INVALID (state {bb[1] & 7}), no commit word")

        # 5. the image for slot B
        t = time.monotonic()
        r = feederctl(b, "upload", IMG_B, "--target", "2")
        dt = time.monotonic() - t
        out = (r.stdout + r.stderr).strip().splitlines()
        check(r.returncode == 0, f"5. feederctl upload build/qemu-wdg/feeder-b.bin --target 2: exit {r.returncode} "
              f"({len(data)} bytes, {dt:.1f} s wall): {out[-1] if out else ''}")
        bb = ask_info(b, 8)
        check(bb[1] & 7 == 2 and bb[6] == 2, f"5. slot B PENDING (state {bb[1] & 7}), commit {bb[6]}")

        # 6. Boot: the bootloader checks the signature, programs the trial
        # word, starts the watchdog, jumps; the image hangs in its set-up
        before = b.word(IWDG)
        check(before != 0x47445749, f"6. before Boot the watchdog is stopped (the bootloader stops it at its reset, "
              f"as a system reset stops the IWDG; block 0x{before:08x})")
        b.send(0x02E, b"\x04")
        b.wait(lambda f: f[0] == ACK and f[1] == b"\x0e", "CommandAck of BootCommand Boot")
        t = time.monotonic()
        # the action follows the ack (20 ms), then the signature check, the
        # start: wait for the watchdog's block to say it is counted (the
        # image sends nothing; every read is a monitor round trip)
        iwdg = b.word(IWDG)
        while (iwdg != 0x47445749 or b.word(IWDG + 12) == 0) and time.monotonic() - t < TIMEOUT:
            iwdg = b.word(IWDG)
        started, trial = b.word(SHARED + 8), b.word(SLOT_B + 264)
        check(trial == 0x4C414954 and started == 1,
              f"6. BootCommand Boot: slot B started on trial (trial word 0x{trial:08x}, started slot {started})")
        hz, limit = b.word(IWDG + 8), b.word(IWDG + 12)
        check(iwdg == 0x47445749 and hz == 1000 and limit == 5000,
              f"6. the watchdog runs during the trial start: started by the bootloader before the jump, 5 s, "
              f"counted by the image's board code before its own watchdog start (block 0x{iwdg:08x}, "
              f"{hz} Hz, limit {limit})")

        # 7. the hang: the bootloader's watchdog resets, B rejected, A again
        f = b.wait(is_hb(lambda s: s == 5), "the bootloader's Heartbeat after the watchdog's reset", 60)
        print(f"  the watchdog's reset: the bootloader answers {time.monotonic() - t:.1f} s wall after Boot")
        f = b.wait(is_hb(lambda s: s != 5), "the application's Heartbeat after the reset", 60)
        check(b.word(SLOT_B + 272) == 0x544A4552 and b.word(SHARED + 8) == 0 and f[1][1] & 0x80,
              f"7. the image hung before its own watchdog start: the watchdog the bootloader started reset the "
              f"board, slot B rejected (0x{b.word(SLOT_B + 272):08x}), slot A runs again (started slot "
              f"{b.word(SHARED + 8)}, State {f[1][0]}, Heartbeat faults 0x{f[1][1] | f[1][2] << 8:04x}: reset fault)")
    finally:
        b.stop()
    print(("PASS" if failures == 0 else f"FAIL ({failures})") + ": test_qemu_boot")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
