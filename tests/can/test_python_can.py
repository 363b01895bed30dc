#!/usr/bin/python3
"""python-can 4 (Debian's python3-can) against our SLCAN-TCP server.

Starts build/host/tests/can/slcan-echo (a can_port SERVER that sends every
frame back with id + 1) on an ephemeral port and talks to it with
can.Bus(interface='slcan', channel='socket://127.0.0.1:PORT') exactly as
with a serial adapter: the set-up handshake, version and serial queries,
frames of every length, remote and extended frames, reconnecting, two
clients sharing the bus; then raw TCP clients sending garbage, which
get BEL replies while the server keeps serving.

Run from the repo root with Debian's python: /usr/bin/python3 (the
script's #! line). Prints one PASS/FAIL line per check; exits 0 if all pass.
"""
import os
import socket
import subprocess
import sys
import time
import traceback

try:
    import can
except ImportError:
    print("FAIL: python-can missing: apt-get install python3-can (and run with /usr/bin/python3)")
    sys.exit(1)

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
ECHO = os.path.join(ROOT, "build", "host", "tests", "can", "slcan-echo")
TIMEOUT = 2.0


def start_echo(*args):
    """Starts slcan-echo; returns (process, port)."""
    if not os.access(ECHO, os.X_OK):
        raise RuntimeError(f"{ECHO} not built (make {os.path.relpath(ECHO, ROOT)})")
    proc = subprocess.Popen([ECHO, "--lifetime", "60", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    line = proc.stdout.readline().strip()
    if not line.startswith("slcan-echo: 127.0.0.1:"):
        proc.kill()
        raise RuntimeError(f"slcan-echo did not start: {line!r} {proc.stderr.read()!r}")
    return proc, int(line.rsplit(":", 1)[1])


def stop_echo(proc):
    """Stops slcan-echo; returns its stderr (its counters)."""
    proc.terminate()
    _, err = proc.communicate(timeout=5)
    return err


def bus(port, **kw):
    # sleep_after_open: python-can waits 2 s after opening the "serial
    # port" by default (for adapters that reset on open); a socket needs none.
    return can.Bus(interface="slcan", channel=f"socket://127.0.0.1:{port}",
                   sleep_after_open=0, **kw)


def expect_echo(b, msg):
    b.send(msg)
    got = b.recv(TIMEOUT)
    assert got is not None, f"no echo for {msg}"
    assert got.arbitration_id == (msg.arbitration_id + 1) & 0x7FF, got
    assert got.is_remote_frame == msg.is_remote_frame, got
    assert not got.is_extended_id, got
    assert got.dlc == msg.dlc, got
    if not msg.is_remote_frame:
        assert bytes(got.data) == bytes(msg.data), got


def raw(port):
    s = socket.create_connection(("127.0.0.1", port), timeout=TIMEOUT)
    s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    return s


def raw_exchange(s, data, want):
    """Sends data, reads exactly len(want) bytes, and checks them."""
    s.sendall(data)
    got = b""
    deadline = time.monotonic() + TIMEOUT
    while len(got) < len(want) and time.monotonic() < deadline:
        chunk = s.recv(4096)
        if not chunk:
            break
        got += chunk
    assert got == want, f"sent {data!r}: got {got!r}, want {want!r}"


# ---- the checks -------------------------------------------------------------

def check_python_can_handshake_bytes(port):
    """What python-can 4 sends on open with bitrate=500000 (C, S6, O, O),
    answered as a Lawicel adapter does: OK, OK, OK, BEL (already open).
    python-can reads none of these replies during set-up; its recv() later
    skips them (a line starting with CR or BEL is no frame)."""
    s = raw(port)
    raw_exchange(s, b"C\rS6\rO\rO\r", b"\r\r\r\a")
    raw_exchange(s, b"t1232AABB\r", b"z\rt1242AABB\r")
    s.close()


def check_frames_every_dlc(port):
    b = bus(port, bitrate=500000)
    try:
        for dlc in range(9):
            expect_echo(b, can.Message(arbitration_id=0x100 + dlc, is_extended_id=False,
                                       data=bytes(range(0xA0, 0xA0 + dlc))))
        expect_echo(b, can.Message(arbitration_id=0x7FF, is_extended_id=False, data=b"\xff"))
        expect_echo(b, can.Message(arbitration_id=0x000, is_extended_id=False, data=b""))
        for dlc in (0, 3, 8):
            expect_echo(b, can.Message(arbitration_id=0x321, is_extended_id=False,
                                       is_remote_frame=True, dlc=dlc))
        # extended frames are sent (Z reply) but the echo's filter takes
        # standard frames only: nothing comes back
        b.send(can.Message(arbitration_id=0x1ABCDEF, is_extended_id=True, data=b"\x01"))
        assert b.recv(0.2) is None
    finally:
        b.shutdown()


def check_version_and_serial(port):
    b = bus(port, bitrate=500000)
    try:
        assert b.get_version(TIMEOUT) == (10, 1), b.get_version(TIMEOUT)
        assert b.get_serial_number(TIMEOUT) == "FEED"
        expect_echo(b, can.Message(arbitration_id=0x55, is_extended_id=False, data=b"ok"))
    finally:
        b.shutdown()


def check_open_without_bitrate(port):
    """No bitrate: python-can sends only O; the adapter opens at the bus rate."""
    b = bus(port)
    try:
        expect_echo(b, can.Message(arbitration_id=0x10, is_extended_id=False, data=b"\x01\x02"))
    finally:
        b.shutdown()


def check_bitrate_errors(port):
    """A rate python-can does not know fails in python-can; a rate the bus
    does not run at gets BEL from the adapter (python-can does not look)."""
    try:
        bus(port, bitrate=300000).shutdown()
        raise AssertionError("python-can accepted bitrate=300000")
    except (ValueError, can.CanInitializationError) as e:
        assert "Invalid bitrate" in str(e), e
    s = raw(port)
    raw_exchange(s, b"S5\rS7\rS8\rS6\r", b"\a\a\a\r")
    s.close()
    expect_reconnect_works(port)


def expect_reconnect_works(port):
    b = bus(port, bitrate=500000)
    try:
        expect_echo(b, can.Message(arbitration_id=0x42, is_extended_id=False, data=b"again"))
    finally:
        b.shutdown()


def check_reconnect(port):
    for _ in range(3):
        expect_reconnect_works(port)


def check_two_clients_share_the_bus(port):
    """The server is a bus of hosts: both clients are served; each gets the
    echoes of its own frames and sees the other's frames and their echoes
    (as every node on a bus sees every frame), never its own back."""
    a = bus(port, bitrate=500000)
    b = bus(port, bitrate=500000)
    try:
        m = can.Message(arbitration_id=0x77, is_extended_id=False, data=b"from b")
        b.send(m)
        got_b = [b.recv(TIMEOUT)]
        assert got_b[0] is not None and got_b[0].arbitration_id == 0x78, got_b
        seen = [a.recv(TIMEOUT), a.recv(TIMEOUT)]
        assert [x.arbitration_id for x in seen if x is not None] == [0x77, 0x78], seen
        assert bytes(seen[0].data) == b"from b", seen
        assert b.recv(0.2) is None  # not its own frame back
        expect_echo(a, can.Message(arbitration_id=0x55, is_extended_id=False, data=b"from a"))
    finally:
        for x in (a, b):
            x.shutdown()


def check_garbage_gets_bel(port):
    s = raw(port)
    raw_exchange(s, b"hello\r", b"\a")
    raw_exchange(s, b"t12\rt8000\rt1239\rt1231\rS9\rX\r", b"\a" * 6)
    raw_exchange(s, bytes(range(1, 13)) + b"\r", b"\a")            # control bytes
    raw_exchange(s, bytes(range(0x80, 0x90)) + b"\r", b"\a")        # high bytes
    raw_exchange(s, b"t1230\r", b"\a")                              # closed channel
    raw_exchange(s, b"A" * 5000 + b"\rV\r", b"\aV1001\r")          # over-long line, then in step
    raw_exchange(s, b"O\rt1230\r", b"\rz\rt1240\r")                 # and still serving
    s.close()
    # a client sending garbage and hanging up does not hurt the next one
    s = raw(port)
    s.sendall(b"\x00\xff" * 3000 + b"t1")
    s.close()
    expect_reconnect_works(port)


CHECKS = [
    check_python_can_handshake_bytes,
    check_frames_every_dlc,
    check_version_and_serial,
    check_open_without_bitrate,
    check_bitrate_errors,
    check_reconnect,
    check_two_clients_share_the_bus,
    check_garbage_gets_bel,
]


def main():
    t0 = time.monotonic()
    try:
        proc, port = start_echo("--bitrate", "500000")
    except RuntimeError as e:
        print(f"FAIL: {e}")
        return 1
    failed = 0
    try:
        for check in CHECKS:
            t = time.monotonic()
            try:
                check(port)
                print(f"PASS: {check.__name__} ({(time.monotonic() - t) * 1000:.0f} ms)")
            except Exception:  # noqa: BLE001 - report every failure and go on
                failed += 1
                print(f"FAIL: {check.__name__}")
                traceback.print_exc(file=sys.stdout)
            if proc.poll() is not None:
                print(f"FAIL: slcan-echo exited with status {proc.returncode}")
                failed += 1
                break
    finally:
        err = stop_echo(proc) if proc.poll() is None else proc.stderr.read()
    print(err.strip())
    print(f"{len(CHECKS) - failed}/{len(CHECKS)} python-can checks passed "
          f"in {time.monotonic() - t0:.2f} s (python-can {can.__version__})")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
