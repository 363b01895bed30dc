#!/usr/bin/python3
"""host-sim on slcan-tcp, driven by an independent client: python-can 4
(Debian's python3-can, interface='slcan', channel='socket://127.0.0.1:PORT')
with every frame encoded and decoded through firmware/proto/feeder.dbc by canmatrix
(Debian's python3-canmatrix); nothing of the firmware's code on this side.

  - HeartbeatRequest -> Heartbeat (State Idle) and Status;
  - SetDrive 150 V / 250 Hz, Enable Run -> CommandAck; Status until the
    estimated speed settles (near 6.8 mm/s), with keep-alives;
  - the Status and Heartbeat periods (20 ms, 100 ms) in feeder time, as the
    bus carried them (host-sim's --can-log);
  - rejections with their Reason by name: OutOfRange, BadLength, BadValue,
    UnknownCommand; GetParam / SetParam -> ParamValue;
  - stop (State Idle), the command timeout (Faults bit 0x10, after 1.3 s of
    feeder time without a command) and ClearFaults; every frame from node
    1's identifiers.

Every wait is for a frame, with a generous budget; the durations that
matter to the firmware are feeder time (host-sim's --can-log, testlib): on
a loaded machine host-sim's real time runs slow, and a period measured on
this side's clock with it. Run with Debian's python (the #! line). Prints
PASS/FAIL lines; exits 0 if all pass.
"""
import decimal
import os
import re
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "lib"))
import testlib  # noqa: E402

try:
    import can
    import canmatrix.formats
except ImportError as e:
    print(f"FAIL: {e}: apt-get install python3-can python3-canmatrix (and run with /usr/bin/python3)")
    sys.exit(1)

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
DBC = os.path.join(ROOT, "firmware", "proto", "feeder.dbc")
NODE = 1
BUDGET = 30.0  # wall seconds for an answer: a loaded machine's budget, not a figure

failures = 0
LOG = None  # host-sim's --can-log


def check(cond, what):
    global failures
    print(("PASS: " if cond else "FAIL: ") + what)
    if not cond:
        failures += 1
    return cond


class Feeder:
    """The feeder as the DBC describes it (node 1's frames; node N's ids are
    (N << 5) | (DBC id - 32))."""

    def __init__(self, bus, db, node):
        self.bus, self.db, self.node = bus, db, node
        self.by_cmd = {f.arbitration_id.id - 32: f for f in db.frames}

    def send(self, name, data=None, **phys):
        f = self.db.frame_by_name(name)
        if data is None:
            # canmatrix 0.9.5's Frame.encode packs raw values: scale first
            raw = {s.name: s.phys2raw(decimal.Decimal(str(phys[s.name]))) for s in f.signals}
            data = bytes(f.encode(raw))
        cmd = f.arbitration_id.id - 32
        self.bus.send(can.Message(arbitration_id=(self.node << 5) | cmd, data=data, is_extended_id=False))

    def decode(self, msg):
        """(name, {signal: DecodedSignal}) or (None, None)."""
        if msg is None or msg.is_extended_id or msg.is_remote_frame or msg.arbitration_id >> 5 != self.node:
            return None, None
        f = self.by_cmd.get(msg.arbitration_id & 0x1F)
        if f is None or len(msg.data) != f.size:
            return None, None
        return f.name, f.decode(bytes(msg.data))

    def wait(self, name, pred=lambda d: True, timeout=BUDGET):
        """The first message `name` with pred(decoded) within timeout."""
        end = time.time() + timeout
        while time.time() < end:
            n, d = self.decode(self.bus.recv(max(0.0, end - time.time())))
            if n == name and pred(d):
                return d
        return None

    def answer(self, cmd_name, timeout=BUDGET):
        """CommandAck or CommandReject for cmd_name: ('ack'|reason name, decoded)."""
        end = time.time() + timeout
        while time.time() < end:
            n, d = self.decode(self.bus.recv(max(0.0, end - time.time())))
            if n in ("CommandAck", "CommandReject") and d["Command"].named_value == cmd_name:
                return ("ack" if n == "CommandAck" else d["Reason"].named_value), d
        return None, None

    def drain(self):
        while self.bus.recv(0) is not None:
            pass


def period_ms(ident, n):
    """The mean feeder-time period (ms) of the last n frames the node sent
    with identifier ident, from the bus log; None if fewer."""
    t = []
    for line in open(LOG):
        f = line.split()
        if len(f) >= 3 and f[1] == "n>h" and f[2].startswith("%03X#" % ident):
            t.append(float(f[0]))
    return 1000 * (t[-1] - t[-1 - n]) / n if len(t) > n else None


def main():
    global LOG
    db = canmatrix.formats.loadp_flat(DBC)
    tmp = tempfile.mkdtemp(prefix="python-can-e2e.")
    LOG = os.path.join(tmp, "can.log")
    t_start = time.time()
    try:
        sim = testlib.HostSim(["--can-log", LOG], seconds=300, tmp=tmp)
    except testlib.Fail as e:
        print(f"FAIL: {e}")
        return 1
    try:
        bus = can.Bus(interface="slcan", channel=f"socket://127.0.0.1:{sim.port}", bitrate=500000, sleep_after_open=0)
        try:
            run(Feeder(bus, db, NODE))
        finally:
            bus.shutdown()
    finally:
        rc, out = sim.stop()
    # real time: a slip is a stall of over 100 ms; how many depends on the
    # machine's load (a figure, printed), the summary line must be there
    slips = re.search(r", (\d+) slips$", out, re.M)
    check(rc == 0 and slips is not None,
          f"host-sim exit {rc}: {[ln for ln in out.splitlines() if ln.startswith('host-sim: CAN:')]}")
    print(("PASS" if not failures else "FAIL") + f": test_python_can_e2e ({time.time() - t_start:.1f} s)")
    return 1 if failures else 0


def run(fd):
    fd.send("HeartbeatRequest", ReplyHeartbeat=1, ReplyStatus=1)
    hb = fd.wait("Heartbeat")
    check(hb is not None and hb["State"].named_value == "Idle", f"Heartbeat: State {hb and hb['State'].named_value}")
    st = fd.wait("Status")
    check(st is not None and st["Voltage_V"].phys_value == 0, "Status: 0 V while idle")

    fd.send("SetDrive", Voltage_V=150, Frequency_Hz=250, RampTime_ms=0)
    check(fd.answer("SetDrive")[0] == "ack", "SetDrive 150 V / 250 Hz: CommandAck")
    fd.send("Enable", Run=1, ClearFaults=0)
    check(fd.answer("Enable")[0] == "ack", "Enable Run=1: CommandAck")

    # Status until the speed settles (means over 0.25 s), keep-alive each time
    means, settled, state = [], None, None
    t_end = time.time() + 4 * BUDGET
    while time.time() < t_end and settled is None:
        fd.send("HeartbeatRequest", ReplyHeartbeat=0, ReplyStatus=0)
        win_end, speeds = time.time() + 0.25, []
        while time.time() < win_end:
            msg = fd.bus.recv(max(0.0, win_end - time.time()))
            n, d = fd.decode(msg)
            if n == "Status":
                speeds.append(float(d["EstSpeed_mm_s"].phys_value))
                volts = d["Voltage_V"].phys_value
            elif n == "Heartbeat":
                state = d["State"].named_value
        if speeds and state == "Running" and volts == 150:
            means.append(sum(speeds) / len(speeds))
            if len(means) >= 3 and max(means[-3:]) - min(means[-3:]) <= 0.05:
                settled = means[-1]
    check(settled is not None and 6.2 <= settled <= 7.5,
          f"EstSpeed_mm_s settles at {settled and round(settled, 3)} mm/s (3 windows of 0.25 s within 0.05; model 6.85)")

    # the periods on the bus, in feeder time (the last 20 Status, 5 Heartbeats)
    ps, ph = period_ms(0x033, 20), period_ms(0x030, 5)
    check(ps is not None and 19.5 <= ps <= 20.5, f"Status every {ps and round(ps, 2)} ms of feeder time (20 ms)")
    check(ph is not None and 97 <= ph <= 103, f"Heartbeat every {ph and round(ph, 1)} ms of feeder time (100 ms)")

    fd.drain()
    fd.send("SetDrive", Voltage_V=400, Frequency_Hz=250, RampTime_ms=0)
    r, _ = fd.answer("SetDrive")
    check(r == "OutOfRange", f"SetDrive 400 V: CommandReject Reason {r}")
    fd.send("SetDrive", data=b"\x00\x00\x00\x00\x00")
    r, _ = fd.answer("SetDrive")
    check(r == "BadLength", f"SetDrive with 5 bytes: CommandReject Reason {r}")
    fd.send("Enable", Run=1, ClearFaults=1)
    r, _ = fd.answer("Enable")
    check(r == "BadValue", f"Enable Run=1 ClearFaults=1: CommandReject Reason {r}")
    fd.send("GetParam", Index=99)
    r, _ = fd.answer("GetParam")
    check(r == "UnknownCommand", f"GetParam Index=99: CommandReject Reason {r}")
    hb = fd.wait("Heartbeat")
    check(hb is not None and hb["LastReject"].named_value == "UnknownCommand" and hb["State"].named_value == "Running",
          f"Heartbeat LastReject {hb and hb['LastReject'].named_value}, still {hb and hb['State'].named_value}")

    fd.send("GetParam", Index=5)
    pv = fd.wait("ParamValue")
    check(pv is not None and pv["Index"].named_value == "vmax_dV" and pv["Value"].phys_value == 2500,
          f"GetParam vmax_dV: ParamValue {pv and pv['Value'].phys_value}")
    fd.send("SetParam", Index=2, Value=50)
    pv = fd.wait("ParamValue")
    check(pv is not None and pv["Index"].named_value == "heartbeat_ms" and pv["Value"].phys_value == 50,
          "SetParam heartbeat_ms 50: ParamValue 50")
    fd.drain()
    n = 0
    for _ in range(12):
        n += fd.wait("Heartbeat") is not None
    ph = period_ms(0x030, 9)
    check(n == 12 and ph is not None and 48.5 <= ph <= 51.5,
          f"then Heartbeats every {ph and round(ph, 1)} ms of feeder time (50 ms; {n} received)")

    fd.send("Enable", Run=0, ClearFaults=0)
    check(fd.answer("Enable")[0] == "ack", "Enable Run=0: CommandAck")
    hb = fd.wait("Heartbeat", lambda d: d["State"].named_value == "Idle")
    check(hb is not None, "stopped: State Idle")

    # the command timeout: run, then silence
    fd.send("Enable", Run=1, ClearFaults=0)
    check(fd.answer("Enable")[0] == "ack", "Enable Run=1 again: CommandAck")
    testlib.feeder_wait(LOG, 1.3)
    fd.drain()
    hb = fd.wait("Heartbeat")
    faults = int(hb["Faults"].raw_value) if hb else 0
    check(hb is not None and faults & 0x10 and hb["State"].named_value in ("Stopping", "Idle"),
          f"1.3 s without a command: State {hb and hb['State'].named_value}, Faults 0x{faults:04X} (0x0010 timeout)")
    fd.send("Enable", Run=2, ClearFaults=1)
    check(fd.answer("Enable")[0] == "ack", "Enable Run=2 (keep) ClearFaults=1: CommandAck")
    hb = fd.wait("Heartbeat")
    check(hb is not None and int(hb["Faults"].raw_value) == 0, f"Faults cleared: 0x{int(hb['Faults'].raw_value) if hb else -1:04X}")


if __name__ == "__main__":
    sys.exit(main())
