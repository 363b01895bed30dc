#!/usr/bin/python3
"""test_can_pacing.py - host-sim's CAN bridge carries frames as a 500 kbit/s
bus would (host-sim/can_bridge.h), over slcan-tcp, from a raw SLCAN client:

  A. the node's own traffic saturates the bus (status_ms 10 and a flood of
     HeartbeatRequests asking for a Heartbeat and a Status each, 4000/s):
     the node's frames reach the host at no more than the bus carries: in
     feeder time (the bus log), no 100 ms holds more of the node's bits than
     the bus carries in 100 ms (+ a frame); in this side's clock, at every
     frame, the bits on the wire of all that arrived since the flood began
     are at most 500 kbit/s (+ 2 %, + 1000 bits for a frame or two in
     flight) times the time since, plus what the bridge may owe from a stall
     shorter than its slip (100 ms of the bus: a loaded machine stopped it,
     it catches up at once; a longer stall it gives up): a bound no load
     can break, only a bridge that does not pace (one that forwards the
     4000 requests' 8000 answers as they come: 800 kbit/s, 150 000 bits
     over in the flood); and a Stop (Enable, id 0x021, which wins
     arbitration over the node's 0x030..) sent into it is acted on within
     10 ms of feeder time (the 20 ms before it >= 95 % busy);
  B. a flood from the host (HeartbeatRequests without answers, 20 000/s,
     more than twice what the bus carries), a Stop into it: the frames
     reach the controller at no more than the bus rate for their size (in
     any 100 ms of feeder time at most 0.1 s * 500 000 / their bits on the
     wire), the host queue's bound is hit and each frame lost logged and
     counted, and the Stop is acted on within 10 ms of feeder time after it
     reached the bridge (before: 5.3 s behind the flood). How busy the bus
     was before that Stop is printed, not checked: it depends on how
     promptly the loaded machine runs host-sim (see below).

Each phase starts from a state it sets: the drive running, as the bus log
says (feeder time), not a wall-time pause after the Enable (a loaded
machine let host-sim read the Enable and the Stop at once, and the Stop
found the drive not started yet). Each phase runs ROUNDS times, the Stops
checked every time; the saturation in A must be seen in one round at least,
so A runs again (at most EXTRA_A more times) until one has: the flood is
this script's, and a machine loaded for long starves it round after round.

Feeder times come from host-sim --can-log (each frame with the feeder time
of its last bit and when it entered the host queue; the drive's state
changes). Prints the figures; exit 0 if all checks pass.
"""
import bisect
import os
import re
import select
import socket
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "lib"))
import testlib  # noqa: E402

BITRATE = 500000
failures = 0


def check(ok, what):
    global failures
    print(("PASS: " if ok else "FAIL: ") + what)
    if not ok:
        failures += 1


def nominal_bits(dlc):
    """A standard data frame, unstuffed, with its intermission."""
    return 47 + 8 * dlc


def wire_bits(id_, data):
    """A standard data frame's bits on the wire, stuff bits and the 13-bit
    trailer (delimiters, ACK, EOF, intermission) included: an oracle written
    apart from host-sim/can/can_bits.c."""
    bits = [0] + [id_ >> i & 1 for i in range(10, -1, -1)] + [0, 0, 0] + [len(data) >> i & 1 for i in range(3, -1, -1)]
    for b in data:
        bits += [b >> i & 1 for i in range(7, -1, -1)]
    crc = 0
    for b in bits:
        nxt = b ^ (crc >> 14 & 1)
        crc = (crc << 1) & 0x7FFF
        if nxt:
            crc ^= 0x4599
    bits += [crc >> i & 1 for i in range(14, -1, -1)]
    stuffed, run, last = 0, 0, None
    for b in bits:
        run = run + 1 if b == last else 1
        last = b
        if run == 5:
            stuffed += 1
            last, run = 1 - b, 1
    return len(bits) + stuffed + 13


def slcan(id_, data):
    return b"t%03X%d%s\r" % (id_, len(data), data.hex().upper().encode())


class Client:
    """A raw SLCAN-over-TCP host: sends lines, collects the node's frames
    (with the wall time they arrived)."""

    def __init__(self, port):
        self.s = socket.create_connection(("127.0.0.1", port), timeout=5)
        self.s.setblocking(False)
        self.buf = b""
        self.frames = []  # (wall s, id, data)
        self.out = b""

    def send(self, line):
        self.out += line
        self.pump(0)

    def flood(self, line, per_ms, seconds, stop_after):
        """Sends line per_ms times every millisecond for seconds, and an
        Enable Stop after stop_after s. Returns (start, end, frames sent)."""
        t0 = time.monotonic()
        sent, k, stop_sent = 0, 0, False
        while time.monotonic() < t0 + seconds:
            k += 1
            self.send(line * per_ms)
            sent += per_ms
            if not stop_sent and time.monotonic() >= t0 + stop_after:
                self.send(slcan(0x021, b"\x00"))
                stop_sent = True
            self.pump(max(0.0, t0 + k * 0.001 - time.monotonic()))
        return t0, time.monotonic(), sent

    def until_state(self, log, mark, state, budget=testlib.WAIT_S):
        """Pumps until host-sim's log shows the drive's state `state` after
        its first `mark` state lines."""
        end = time.monotonic() + budget
        while time.monotonic() < end:
            self.pump(0.01)
            if any(sname == state for _, sname in read_log(log)[1][mark:]):
                return
        raise RuntimeError("the drive was not %s within %.0f s" % (state, budget))

    def until(self, pred, budget=testlib.WAIT_S):
        end = time.monotonic() + budget
        while time.monotonic() < end:
            self.pump(0.01)
            if pred():
                return
        raise RuntimeError("host-sim did not read the flood within %.0f s" % budget)

    def pump(self, timeout):
        end = time.monotonic() + timeout
        while True:
            left = max(0.0, end - time.monotonic())
            w = [self.s] if self.out else []
            r, wr, _ = select.select([self.s], w, [], left)
            if wr:
                try:
                    n = self.s.send(self.out)
                    self.out = self.out[n:]
                except BlockingIOError:
                    pass
            if r:
                chunk = self.s.recv(1 << 16)
                if not chunk:
                    raise RuntimeError("host-sim closed the connection")
                now = time.monotonic()
                self.buf += chunk
                *lines, self.buf = re.split(rb"[\r\x07]", self.buf)
                for ln in lines:
                    m = re.fullmatch(rb"t([0-9A-F]{3})([0-8])([0-9A-F]*)", ln)
                    if m:
                        self.frames.append((now, int(m.group(1), 16), bytes.fromhex(m.group(3).decode())))
            if time.monotonic() >= end and not self.out:
                return
            if not r and not wr and left == 0:
                return


def read_log(path):
    frames, states = [], []
    for ln in open(path):
        m = re.match(r"# ([0-9.]+) state (\S+)", ln)
        if m:
            states.append((float(m.group(1)), m.group(2)))
            continue
        m = re.match(r"([0-9.]+) (h>n|n>h|drop) ([0-9A-F]+)#([0-9A-F]*)(?: q=([0-9.]+))?", ln)
        if m:
            frames.append((float(m.group(1)), m.group(2), int(m.group(3), 16), m.group(4),
                           float(m.group(5)) if m.group(5) else None))
    return frames, states


def flood_seen(path, req):
    """How many of a flood's HeartbeatRequests (data req) host-sim took from
    the port: on the bus (h>n) or lost to its host queue (drop)."""
    want = "023#" + req.hex().upper()
    n = 0
    with open(path) as f:
        for ln in f:
            p = ln.split()
            if len(p) >= 3 and p[1] in ("h>n", "drop") and p[2] == want:
                n += 1
    return n


def a_saturated(path):
    """An A round's Stop (021#00 after a flood of 023#03) with the bus at
    least 95 % busy in the 20 ms before it, in the log so far."""
    frames, _ = read_log(path)
    flood = False
    for f in frames:
        if f[1] == "h>n" and f[2] == 0x023:
            flood = f[3] == "03"
        elif f[1] == "h>n" and f[2] == 0x021 and f[3] == "00" and flood and busy_before(frames, f[4], 0.02) >= 0.95:
            return True
    return False


def peak_in_window(times, window=0.1):
    """The most frames ending in any (t, t + window] with t a frame's end:
    frames wholly inside the window."""
    times = sorted(times)
    return max((bisect.bisect_right(times, t + window) - bisect.bisect_right(times, t) for t in times), default=0)


def busy_before(frames, t, span):
    """The bus's busy fraction over (t - span, t]: the part of each frame's
    time on the wire (from its last bit back) inside it (drops excluded)."""
    busy = 0.0
    for f in frames:
        if f[1] == "drop" or not t - span - 0.001 < f[0] <= t + 0.001:
            continue
        start = f[0] - wire_bits(f[2], bytes.fromhex(f[3])) / BITRATE
        busy += max(0.0, min(f[0], t) - max(start, t - span))
    return busy / span


ROUNDS = 2      # each phase runs this often: the saturation needs one round the machine's load left alone
EXTRA_A = 10    # at most this many more A rounds, until one saturated the bus
SLIP_BITS = 0.1 * BITRATE  # host-sim's bridge catches up a stall of up to 100 ms at once (can_bridge.c, max_behind)
FLOOD_S = 0.5   # a flood's length (wall time)
STOP_AT = 0.35  # the Stop, into it


def main():
    global failures
    tmp = os.environ.get("PACING_TMP") or tempfile.mkdtemp()
    log = os.path.join(tmp, "bus.log")
    try:
        hs = testlib.HostSim(["--can-log", log], seconds=300, tmp=tmp)
    except testlib.Fail as e:
        print(f"FAIL: {e}")
        return 1
    phases = []  # (name, frames sent, node frames the host got, their bits, the span they arrived in)
    try:
        if not re.match(r"host-sim: CAN on 127\.0\.0\.1:\d+ \(slcan-tcp\), node 1, 500000 bit/s", hs.output()):
            print("FAIL: host-sim's first line: " + hs.output())
            return 1
        c = Client(hs.port)
        c.send(b"C\rS6\rO\r")
        c.send(slcan(0x025, bytes([3, 10, 0, 0, 0])))        # SetParam status_ms 10
        c.send(slcan(0x025, bytes([4, 0, 0, 0, 0])))         # SetParam cmd_timeout_ms 0
        c.send(slcan(0x022, bytes.fromhex("DC05A8610000")))  # SetDrive 150.0 V 250.00 Hz ramp 0
        c.pump(0.1)
        # A: HeartbeatRequests asking for a Heartbeat and a Status, 4000/s:
        #    the node's answers saturate the bus
        # B: HeartbeatRequests without answers, 20 000/s: the host's
        #    frames do
        # ROUNDS of both, then A again (at most EXTRA_A times) until one A
        # saturated the bus before its Stop: the flood is this process's,
        # and a machine loaded for long (load 33) starves it round after
        # round; the saturation is the premise of A's Stop, not a property
        PHASES = {"A": (b"\x03", 4), "B": (b"\x00", 20)}
        plan = ["A", "B"] * ROUNDS + ["A?"] * EXTRA_A
        for name in plan:
            if name == "A?":
                if a_saturated(log):
                    break
                name = "A"
            req, per_ms = PHASES[name]
            mark = len(read_log(log)[1])
            c.send(slcan(0x021, b"\x01"))  # Enable: run
            c.until_state(log, mark, "running")
            c.pump(0.1)  # (the frames from before, read)
            mark = len(read_log(log)[1])
            n0, seen0 = len(c.frames), flood_seen(log, req)
            t0, t1, sent = c.flood(slcan(0x023, req), per_ms, FLOOD_S, STOP_AT)
            # until host-sim has read the whole flood (a loaded machine
            # leaves it in the socket) and acted on its Stop
            c.until_state(log, mark, "stopping")
            c.until(lambda: flood_seen(log, req) >= seen0 + sent)
            c.pump(0.1)
            got = c.frames[n0:]  # since the flood started
            cum, excess = 0, -1e9
            for f in got:
                cum += wire_bits(f[1], f[2])
                excess = max(excess, cum - 1.02 * BITRATE * (f[0] - t0))
            span = (got[-1][0] - t0) if got else 0.0
            phases.append((name, sent, len(got), cum, span, excess))
        c.s.close()
    except RuntimeError as e:
        print(f"FAIL: {e}")
        failures += 1
    finally:
        _, out = hs.stop()
    print(out.strip())
    if failures:
        return 1
    frames, states = read_log(log)

    # The node's frames as the host received them (A: the node saturates the
    # bus), from the flood's start to the last one: at most the bus rate (the
    # bridge never runs ahead of the wall clock; + 2 % and a frame for the
    # clocks' resolution and one frame in flight)
    for name, sent, n, bits, span, excess in phases:
        if name == "A":
            check(span > 0 and excess <= 1000 + SLIP_BITS,
                  "A: %d requests; the node's %d frames reached the host at no more than the bus rate: at most %+.0f "
                  "bits beyond 510 kbit/s since the flood began (<= 1000 + %.0f, the bridge's catch-up after a stall; "
                  "%.0f bit/s on average over %.2f s)" % (sent, n, excess, SLIP_BITS, bits / span if span else 0, span))
    # ... and in feeder time, where no load enters: the node's frames in any
    # 100 ms of the bus log, at most what the bus carries (+ one frame)
    node = [(f[0], wire_bits(f[2], bytes.fromhex(f[3]))) for f in frames if f[1] == "n>h"]
    node_t = [t for t, _ in node]
    cum = [0]
    for _, b in node:
        cum.append(cum[-1] + b)
    peak_bits = max((cum[bisect.bisect_right(node_t, t + 0.1)] - cum[bisect.bisect_right(node_t, t)] for t in node_t),
                    default=0)
    check(0 < peak_bits <= 0.1 * BITRATE + 160,
          "the node's frames in feeder time: at most %d bits in any 100 ms of the bus log (the bus carries %d, + a "
          "frame)" % (peak_bits, 0.1 * BITRATE))

    # Each Stop (021#00), in order: A, B, A, B, ...: acted on (the drive's
    # state leaves running) within 10 ms of feeder time after it entered the
    # bridge, and how busy the bus was in the 20 ms before it
    stops = [f for f in frames if f[1] == "h>n" and f[2] == 0x021 and f[3] == "00"]
    check(len(stops) == len(phases), "%d Stops on the bus (%d sent)" % (len(stops), len(phases)))
    saturated = {"A": 0.0, "B": 0.0}
    for k, st in enumerate(stops):
        name = phases[k][0] if k < len(phases) else "?"
        q = st[4]
        acted = [t for t, sname in states if t >= q and sname in ("stopping", "idle")]
        lat = acted[0] - q if acted else None
        busy = busy_before(frames, q, 0.02)
        saturated[name] = max(saturated[name], busy)
        check(lat is not None and lat <= 0.010,
              "%s: Stop sent into a bus %.0f %% busy (the 20 ms before it), acted on %s later (<= 10 ms of feeder "
              "time)" % (name, 100 * busy, "%.2f ms" % (lat * 1e3) if lat is not None else "never"))
    check(saturated["A"] >= 0.95, "A: the node's traffic saturated the bus before a Stop in one round at least "
          "(%.1f %% busy)" % (100 * saturated["A"]))
    # B's load before its Stop depends on the machine: the bridge reads the
    # port when it runs, and its host queue (32 frames, 3.7 ms of such a
    # flood) can not bridge a process that waits for a CPU longer than that
    print("B: the bus was at most %.1f %% busy in the 20 ms before a Stop (the host's flood, after its queue's "
          "losses)" % (100 * saturated["B"]))

    # B: the host's flood as the controller received it
    flood_t = [f[0] for f in frames if f[1] == "h>n" and f[2] == 0x023 and f[3] == "00"]
    dropped = sum(1 for f in frames if f[1] == "drop" and f[2] == 0x023 and f[3] == "00")
    n_flood = sum(p[1] for p in phases if p[0] == "B")
    peak = peak_in_window(flood_t)
    fb = wire_bits(0x023, b"\x00")
    top = int(0.1 * BITRATE / fb)
    check(peak <= top, "B: the flood reached the controller at no more than the bus rate: at most %d frames in "
          "100 ms of feeder time (%d frames/s); the bus carries %d of them (%d bits each on the wire, %d unstuffed)"
          % (peak, peak * 10, top, fb, nominal_bits(1)))
    lost = re.search(r"(\d+) host frames lost to a full host queue", out)
    check(dropped > 0 and len(flood_t) + dropped == n_flood and lost is not None and int(lost.group(1)) >= dropped,
          "B: the host queue's bound is hit, each frame lost logged and counted: %d delivered + %d lost = %d "
          "sent (host-sim counts %s lost)" % (len(flood_t), dropped, n_flood, lost.group(1) if lost else "?"))
    print("test_can_pacing: %s" % ("all checks passed" if not failures else "%d check(s) failed" % failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
