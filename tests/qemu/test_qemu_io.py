#!/usr/bin/python3
"""test_qemu_io.py - the machine's digital I/O (hal/hal_io.h) on the QEMU
board, whose netduinoplus2 models no GPIO: the stand-in
(boards/qemu-netduinoplus2/hal_io.c) driven over the board's SLCAN line.

  1. QEMU boots the bootloader and the factory slot A (as `make qemu`); the
     application's Heartbeat comes; the ready output (qemu_io_outputs, read
     with the monitor's xp at the address nm gives) is on, the hopper off;
  2. !I01 (the track-end gate blocked) answers CR and queues one edge on
     the family's edge queue (boards/stm32f4/edge_in.c: Q, its head one
     more, the entry input 0, level 1), which the main loop drains (its
     tail equal to its head); !I00 a second edge, level 0, timed later on
     TIM5's microsecond; !I05 two edges at once (gate 1 and enable, one
     time); !I20 (no such input) answers BEL and queues nothing;
  3. the levels word (hal_io_inputs) follows;
  4. hal_board_uid gives "QEMU", four zero bytes and the instance number
     the launcher wrote (7, QEMU's generic loader into the .noinit block),
     as app_init kept it (app_uid_bytes).
Exit 0 if all checks pass. Needs build/qemu-netduinoplus2/{boot.elf,
feeder.elf, feeder-factory.bin}, qemu-system-arm."""
import os
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import test_qemu_boot as qb  # noqa: E402  (the harness: Board, check)

ELF = os.path.join(qb.B, "feeder.elf")


def symbol(name):
    out = subprocess.run(["arm-none-eabi-nm", ELF], capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        f = line.split()
        # the name, or the one link-time optimisation gives a static it
        # moves between its partitions ("Q.lto_priv.0")
        if len(f) == 3 and (f[2] == name or f[2].startswith(name + ".lto_priv.")):
            return int(f[0], 16)
    raise SystemExit(f"FAIL: {name} not in {ELF}")


def entry(b, q, k):
    """The edge queue's entry k: (t_us, input, level)."""
    a = q + (k & 63) * 8
    w1 = b.word(a + 4)
    return b.word(a), w1 & 0xFF, (w1 >> 8) & 0xFF


def main():
    q, outs, ins = symbol("Q"), symbol("qemu_io_outputs"), symbol("inputs")
    uid_block, uid = symbol("qemu_uid"), symbol("app_uid_bytes")
    # the launcher's instance number for hal_board_uid (README): 7
    b = qb.Board(extra=("-device", f"loader,addr=0x{uid_block:x},data=0x44495551,data-len=4",
                        "-device", f"loader,addr=0x{uid_block + 4:x},data=7,data-len=4"))
    try:
        b.connect()
        b.wait(qb.is_hb(lambda s: s != 5), "the application's first Heartbeat")
        b.frames(0.3)  # the main loop has run its 1 ms work many times
        qb.check(b.word(outs) == 1, f"1. ready output on, hopper off (outputs 0x{b.word(outs):x})")
        words = [b.word(uid + 4 * k) for k in range(3)]
        got = b"".join(w.to_bytes(4, "little") for w in words)
        qb.check(got == b"QEMU\0\0\0\0" + (7).to_bytes(4, "big"),
                 f"1. hal_board_uid: the launcher's instance 7 ({got.hex()})")
        head0 = b.word(q + 512)

        def command(line, want):
            b.buf = b""
            b.s.sendall(line)
            raw = b.read_raw(0.3)
            return want in raw

        qb.check(command(b"!I01\r", b"\r"), "2. !I01 answered")
        time.sleep(0.2)
        head, tail = b.word(q + 512), b.word(q + 516)
        t1, i1, l1 = entry(b, q, head0)
        qb.check(head == head0 + 1 and tail == head and (i1, l1) == (0, 1),
                 f"2. !I01: one edge queued (head {head0} -> {head}), input {i1} level {l1}, drained (tail {tail})")
        qb.check(command(b"!I00\r", b"\r"), "2. !I00 answered")
        time.sleep(0.2)
        t2, i2, l2 = entry(b, q, head0 + 1)
        qb.check(b.word(q + 512) == head0 + 2 and (i2, l2) == (0, 0) and 0 < (t2 - t1) % (1 << 32) < 60_000_000,
                 f"2. !I00: the trailing edge, input {i2} level {l2}, {(t2 - t1) % (1 << 32)} us after the leading")
        qb.check(command(b"!I05\r", b"\r"), "2. !I05 answered")
        time.sleep(0.2)
        ta, ia, la = entry(b, q, head0 + 2)
        tb, ib, lb = entry(b, q, head0 + 3)
        qb.check(b.word(q + 512) == head0 + 4 and (ia, la, ib, lb) == (0, 1, 2, 1) and ta == tb,
                 f"2. !I05: gate 1 and enable rise at one time ({ta} us, {tb} us)")
        qb.check(b.word(ins) == 5, f"3. the levels word follows (0x{b.word(ins):x})")
        qb.check(command(b"!I20\r", b"\x07"), "2. !I20 (no such input) answered BEL")
        time.sleep(0.2)
        qb.check(b.word(q + 512) == head0 + 4 and b.word(ins) == 5, "2. !I20 queued nothing, changed nothing")
    finally:
        b.stop()
    print(("PASS" if qb.failures == 0 else f"FAIL ({qb.failures})") + ": test_qemu_io")
    return 1 if qb.failures else 0


if __name__ == "__main__":
    sys.exit(main())
