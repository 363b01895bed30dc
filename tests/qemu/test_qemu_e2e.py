#!/usr/bin/python3
"""End to end: the feeder firmware on QEMU's netduinoplus2 (an STM32F405),
commanded over CAN-on-SLCAN with python-can, as a user would.

  1. host-sim runs the same command (150 V, 250 Hz, 2 s, no sensor) for the
     reference estimate of the part speed;
  2. QEMU boots build/qemu-netduinoplus2/feeder.elf with -icount
     shift=3,sleep=off, USART1 (the board's SLCAN adapter) on a local TCP
     port, the monitor on another;
  3. python-can's slcan interface connects over socket:// (sleep_after_open=0,
     bitrate 500000: its C S6 O O set-up), asks the adapter's version and
     serial number (the SLCAN smoke test), and waits for the first Heartbeat;
  4. over the protocol of firmware/proto/feeder.dbc (encoded and decoded with
     canmatrix): sensor_mode left at 1 (no feeder under QEMU: the
     accelerometer reads a flat mid-scale, which the firmware must flag as
     sensor-fault while running, and then run the observer on the model
     alone); two bad commands, a SetDrive above f_max and a SetDrive of the
     wrong length, each answered by a CommandReject (OutOfRange, BadLength);
     SetDrive 150 V / 250 Hz and Enable, each answered by a CommandAck;
  5. with a HeartbeatRequest keep-alive (the command timeout), 2 s of
     virtual time counted in Status frames (one per status_ms = 20 ms of
     ticks), then: the ramped Status values reached 150.0 V / 250.00 Hz, the
     Heartbeat says Running, and the mean estimated speed over the last 1 s
     is within 5 % of host-sim's estimated_speed_mm_s (its figure is the
     mean over its last 1 s as well);
     Through QEMU's monitor (xp at the addresses nm gives), while running:
     the board's outputs enabled and the bridge duties moving;
  6. Enable Run = 0 (CommandAck), the drive ramps down to Idle and the
     outputs are disabled; the board's diagnostics block (qemu_diag): the
     tick came from TIM2 at 40000 Hz without an overrun;
  7. SetParam heartbeat_ms = 50 and ConfigCommand Save; then the board's
     debug SLCAN command !T masks the tick's interrupt (the main loop runs
     on): the main loop stops kicking (the tick count no longer moves) and
     the watchdog, on its own clock (SysTick while the tick is TIM2), resets
     the MCU; python-can reopens the channel and the first Heartbeat reports
     the reset (0x0080) and no configuration reset, heartbeat_ms is still 50
     (the RAM slots survive a reset), Diag says why (HardFault with
     exception 0: the emulated watchdog), and the tick now runs from SysTick
     (hal_tick.c: TIM2 can not after a reset);
  8. through QEMU's gdb stub, the CPU is put into an endless loop in thread
     mode (the main loop stuck, the tick running): the watchdog resets the
     MCU again after its 1.5 s of ticks, reported as in 7.

Periods in the firmware are ticks: virtual time, which under -icount runs
at its own pace (about 1-2 virtual seconds per wall second on this
machine, depending on load); the test waits for frames, never for wall
time, except for generous timeouts. Prints what it measured and one final
PASS/FAIL line; exit status 0 on pass.

Run from anywhere with Debian's python (/usr/bin/python3, the #! line):
python3-can, python3-canmatrix, qemu-system-arm; the image and host-sim
built (make test-programs does both).
"""
import contextlib
import io
import json
import os
import re
import socket
import subprocess
import sys
import time
from decimal import Decimal

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "lib"))
import testlib  # noqa: E402

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
ELF = os.environ.get("QEMU_FEEDER_ELF") or os.path.join(ROOT, "build", "qemu-netduinoplus2", "feeder.elf")
# QEMU boots as a flashed board starts: the bootloader, and the
# application's factory image in slot A (ELF above: its symbols)
BOOT_ELF = os.path.join(os.path.dirname(ELF), "boot.elf")
FACTORY_BIN = os.path.join(os.path.dirname(ELF), "feeder-factory.bin")
HOST_SIM = os.path.join(ROOT, "build", "host", "host-sim")
DBC = os.path.join(ROOT, "firmware", "proto", "feeder.dbc")
NM = os.environ.get("ARM_PREFIX", "arm-none-eabi-") + "nm"

NODE = 1                    # the default node id
VOLTAGE_V = 150.0
FREQ_HZ = 250.0
RUN_S = 2.0                 # virtual seconds after Enable, as host-sim --seconds 2
WINDOW_S = 1.0              # the estimate is the mean over the last second
STATUS_MS = 20              # the default status period (checked below)
SPEED_TOL = 0.05
WALL_LIMIT_S = 300.0        # the whole test (a budget: a loaded machine)
REPLY_TIMEOUT_S = 30.0      # one answer (wall time: a budget)
KEEPALIVE_S = 0.1           # HeartbeatRequest period (wall); the timeout is 1 s virtual

T0 = time.monotonic()


def elapsed():
    return time.monotonic() - T0


class Fail(Exception):
    pass


def check(cond, what):
    if not cond:
        raise Fail(what)
    print(f"  ok   {what}")


def load_modules():
    try:
        import can
    except ImportError:
        raise Fail("python-can missing: apt-get install python3-can (run with /usr/bin/python3)")
    # canmatrix prints a line about formats it lacks (ldf) on import
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        try:
            import canmatrix.formats
        except ImportError:
            raise Fail("canmatrix missing: apt-get install python3-canmatrix")
    return can, canmatrix.formats


class Protocol:
    """firmware/proto/feeder.dbc through canmatrix. The DBC describes node 1:
    identifier = (node << 5) | cmd, cmd = the DBC identifier - 32."""

    def __init__(self, formats, path):
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            self.db = formats.loadp_flat(path)
        self.by_cmd = {}
        for f in self.db.frames:
            self.by_cmd[f.arbitration_id.id & 0x1F] = f
        for name in ("Enable", "SetDrive", "HeartbeatRequest", "SetParam", "Heartbeat",
                     "CommandReject", "CommandAck", "Status", "ParamValue"):
            if self.db.frame_by_name(name) is None:
                raise Fail(f"{path}: no message {name}")

    def frame(self, name):
        return self.db.frame_by_name(name)

    def cmd(self, name):
        return self.frame(name).arbitration_id.id & 0x1F

    def encode(self, name, **phys):
        """(identifier for NODE, data) from physical values or value names."""
        f = self.frame(name)
        raw = {}
        for s in f.signals:
            v = phys.pop(s.name, 0)
            raw[s.name] = int(s.phys2raw(v if isinstance(v, str) else Decimal(str(v))))
        if phys:
            raise ValueError(f"{name}: no signals {sorted(phys)}")
        return (NODE << 5) | self.cmd(name), bytes(f.encode(raw))

    def decode(self, msg):
        """(message name, {signal: (raw, phys, value name or None)}) for a frame
        from NODE, or (None, None)."""
        if msg.is_extended_id or msg.is_remote_frame or (msg.arbitration_id >> 5) != NODE:
            return None, None
        f = self.by_cmd.get(msg.arbitration_id & 0x1F)
        if f is None or len(msg.data) != f.size:
            return None, None
        out = {}
        for k, v in f.decode(bytes(msg.data)).items():
            named = v.named_value if isinstance(getattr(v, "named_value", None), str) else None
            out[k] = (int(v.raw_value), float(v.phys_value), named)
        return f.name, out

    def fault_names(self, bits):
        """The Heartbeat Faults bits by the DBC's comment ("0x0001 break, ...")."""
        comment = self.frame("Heartbeat").signal_by_name("Faults").comment or ""
        names = [(int(b, 16), n.strip()) for b, n in re.findall(r"(0x[0-9A-Fa-f]+) ([^,;.()]+)", comment)]
        return ", ".join(n for b, n in names if bits & b) or "none"

    def value_name(self, message, signal, raw):
        s = self.frame(message).signal_by_name(signal)
        return s.values.get(raw, str(raw))


def host_sim_reference():
    if not os.access(HOST_SIM, os.X_OK):
        raise Fail(f"{HOST_SIM} not built (make {os.path.relpath(HOST_SIM, ROOT)})")
    out = subprocess.run([HOST_SIM, "--voltage", str(int(VOLTAGE_V)), "--freq", str(int(FREQ_HZ)),
                          "--seconds", str(int(RUN_S)), "--sensor", "none", "--json"],
                         capture_output=True, text=True, timeout=60)
    if out.returncode != 0:
        raise Fail(f"host-sim failed ({out.returncode}): {out.stderr.strip()}")
    return json.loads(out.stdout)


def symbols(*names):
    """Addresses of the board's data symbols (qemu_board.h) in the image."""
    out = subprocess.run([NM, ELF], capture_output=True, text=True, check=True).stdout
    addr = {}
    for name in names:
        m = re.search(rf"^([0-9a-f]+) [bBdD] {re.escape(name)}$", out, re.M)
        if not m:
            raise Fail(f"{ELF}: no symbol {name}")
        addr[name] = int(m.group(1), 16)
    return addr


class Qemu:
    """The board (tests/lib/testlib.py: `make qemu`'s command, the serial
    port and the monitor and gdb sockets without a race for free ports)."""

    def __init__(self):
        try:
            self.board = testlib.QemuBoard(boot=BOOT_ELF, factory=FACTORY_BIN, gdb=True)
        except testlib.Fail as e:
            raise Fail(str(e))
        if not os.path.exists(ELF):
            self.board.stop()
            raise Fail(f"{ELF} not built (make firmware BOARD=qemu-netduinoplus2)")
        self.port, self.gdb_path, self.started = self.board.port, self.board.gdb_path, self.board.started

    def wait_adapter(self):
        """Until USART1 answers V (QEMU drops what reaches a USART the
        firmware has not enabled yet, so python-can's set-up must not come
        before). Returns the seconds since QEMU started."""
        deadline = time.monotonic() + REPLY_TIMEOUT_S
        with socket.create_connection(("127.0.0.1", self.port), timeout=2) as s:
            s.settimeout(0.05)
            got = b""
            while time.monotonic() < deadline:
                s.sendall(b"\rV\r")
                try:
                    got += s.recv(4096)
                except socket.timeout:
                    pass
                if b"V2001\r" in got:
                    return time.monotonic() - self.started
        raise Fail(f"the SLCAN adapter did not answer V within {REPLY_TIMEOUT_S:.0f} s: {got[-40:]!r}")

    def monitor(self, command):
        return self.board.monitor(command)

    def read_words(self, addr, n):
        text = self.monitor(f"xp /{n}wx 0x{addr:x}")
        words = [int(w, 16) for w in re.findall(r"0x([0-9a-f]{8})\b", text.split(":", 1)[-1])]
        if len(words) < n:
            raise Fail(f"monitor xp gave {text!r}")
        return words[:n]

    def output(self):
        return self.board.output()

    def stop(self):
        self.board.stop()


class GdbStub:
    """Just enough of the GDB remote protocol (QEMU's -gdb) to stop the CPU,
    read and write memory and registers, and let it run on."""

    def __init__(self, path):
        self.s = testlib.connect_unix(path, REPLY_TIMEOUT_S)
        self.buf = b""
        self.stop()
        # QEMU answers p/P (one register) only to a client that has read the
        # target description (xpsr is register 25 in arm-m-profile.xml)
        self.cmd("qSupported:xmlRegisters=arm")
        self.cmd("qXfer:features:read:target.xml:0,ffb")

    def _reply(self):
        deadline = time.monotonic() + REPLY_TIMEOUT_S
        while time.monotonic() < deadline:
            m = re.search(rb"\$([^#]*)#[0-9a-fA-F]{2}", self.buf)
            if m:
                self.buf = self.buf[m.end():]
                self.s.sendall(b"+")
                return m.group(1).decode()
            self.buf += self.s.recv(4096)
        raise Fail("no answer from QEMU's gdb stub")

    def cmd(self, pkt):
        data = pkt.encode()
        self.s.sendall(b"$" + data + b"#%02x" % (sum(data) & 0xFF))
        return self._reply()

    def stop(self):
        self.s.sendall(b"\x03")
        return self._reply()

    def reg(self, n):
        return int.from_bytes(bytes.fromhex(self.cmd(f"p{n:x}")), "little")

    def set_reg(self, n, v):
        if self.cmd(f"P{n:x}={v.to_bytes(4, 'little').hex()}") != "OK":
            raise Fail(f"gdb stub: register {n} not written")

    def write(self, addr, data):
        if self.cmd(f"M{addr:x},{len(data):x}:{data.hex()}") != "OK":
            raise Fail(f"gdb stub: 0x{addr:x} not written")

    def cont(self):
        data = b"c"
        self.s.sendall(b"$" + data + b"#%02x" % (sum(data) & 0xFF))

    def close(self):
        self.s.close()


class Link:
    """python-can on the board's SLCAN adapter, with the protocol decoded."""

    def __init__(self, can, proto, port):
        self.can, self.proto = can, proto
        self.bus = can.Bus(interface="slcan", channel=f"socket://127.0.0.1:{port}",
                           bitrate=500000, sleep_after_open=0)
        self.last_keepalive = 0.0
        self.keepalive = False
        self.statuses = []          # (phys dict) every Status since the last mark
        self.heartbeat = None       # the last Heartbeat (decoded)
        self.counts = {}

    def send(self, name, **phys):
        ident, data = self.proto.encode(name, **phys)
        self.send_raw(ident, data)

    def send_raw(self, ident, data):
        self.bus.send(self.can.Message(arbitration_id=ident, data=data, is_extended_id=False))

    def poll(self, timeout):
        """One frame or None; keeps the statuses and heartbeat, the keep-alive."""
        if self.keepalive and time.monotonic() - self.last_keepalive >= KEEPALIVE_S:
            self.last_keepalive = time.monotonic()
            self.send("HeartbeatRequest", ReplyHeartbeat=0, ReplyStatus=0)
        msg = self.bus.recv(timeout)
        if msg is None:
            return None, None
        name, sig = self.proto.decode(msg)
        if name is None:
            return None, None
        self.counts[name] = self.counts.get(name, 0) + 1
        if name == "Status":
            self.statuses.append({k: v[1] for k, v in sig.items()})
        elif name == "Heartbeat":
            self.heartbeat = sig
        return name, sig

    def wait_for(self, want, what, timeout=REPLY_TIMEOUT_S, match=None):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            name, sig = self.poll(min(0.05, max(0.0, deadline - time.monotonic())))
            if name == want and (match is None or match(sig)):
                return sig
        raise Fail(f"no {want} within {timeout:.0f} s wall ({what})")

    def expect_answer(self, cmd_name, what):
        """The CommandAck or CommandReject for cmd_name: ('ack'|'reject', reason name)."""
        cmd = self.proto.cmd(cmd_name)
        deadline = time.monotonic() + REPLY_TIMEOUT_S
        while time.monotonic() < deadline:
            name, sig = self.poll(0.05)
            if name == "CommandAck" and sig["Command"][0] == cmd:
                return "ack", None
            if name == "CommandReject" and sig["Command"][0] == cmd:
                return "reject", self.proto.value_name("CommandReject", "Reason", sig["Reason"][0])
        raise Fail(f"no answer to {cmd_name} within {REPLY_TIMEOUT_S:.0f} s wall ({what})")

    def close(self):
        self.bus.shutdown()


def stick_main_loop(qemu, loop_at):
    """Puts the CPU, in thread mode, into `cpsie i; b .` at loop_at (free RAM
    at the end of .noinit): the main loop stops kicking the watchdog while
    the tick interrupt goes on (cpsie: in case it was caught between
    hal_irq_save and hal_irq_restore; QEMU 7.2's stub does not show
    PRIMASK). Returns the seconds it took to catch thread mode."""
    gdb = GdbStub(qemu.gdb_path)
    t = time.monotonic()
    try:
        gdb.write(loop_at, bytes.fromhex("62b6fee7"))    # cpsie i; b . (Thumb)
        for _ in range(50):
            if (gdb.reg(25) & 0x1FF) == 0:           # xPSR.IPSR = 0: thread mode
                gdb.set_reg(15, loop_at)
                gdb.cont()
                return time.monotonic() - t
            gdb.cont()
            time.sleep(0.05)                         # let it run (a shorter stop may come first)
            gdb.stop()
        raise Fail("the CPU never stopped in thread mode")
    finally:
        gdb.close()


def wait_reset(link, proto, t0, what):
    """After a stall that must end in a watchdog reset: silence (what was sent
    before still arriving first), then, reopening the adapter the reset
    closed, the first Heartbeat. Checks it reports the reset and the saved
    configuration; returns it."""
    quiet_from = time.monotonic()
    while time.monotonic() - quiet_from < 0.3 and time.monotonic() - t0 < 5:
        if link.poll(0.05)[0] is not None:
            quiet_from = time.monotonic()
    check(time.monotonic() - quiet_from >= 0.3, f"{what}: no periodic frames")
    hb = None
    # generous: on the SysTick tick (after the first reset) the 1.5 virtual
    # seconds took up to 12 s wall on this loaded 2-core machine
    while hb is None and time.monotonic() - t0 < 45:
        link.bus.open()                          # the reset closed the adapter
        deadline = time.monotonic() + 0.2
        while time.monotonic() < deadline:
            name, sig = link.poll(0.05)
            if name == "Heartbeat" and sig["State"][0] != 5:   # not the bootloader's
                hb = sig
                break
    if hb is None:
        raise Fail(f"no Heartbeat after {what} (no watchdog reset?)")
    print(f"watchdog: {what}; the next Heartbeat {time.monotonic() - t0:.2f} s wall later: {hb['State'][2]}, "
          f"faults 0x{hb['Faults'][0]:04x} = {proto.fault_names(hb['Faults'][0])}")
    check(hb["Faults"][0] & 0x0080, f"{what}: the reset is reported (last reset by watchdog or CPU fault)")
    check(not hb["Faults"][0] & 0x0040, f"{what}: the saved configuration was loaded (no config reset)")
    # the first Heartbeat heard after the reset: the adapter is reopened
    # in 0.2 s windows, so under load a few (every 50 ms) go unheard
    check(hb["Counter"][0] < 20, f"{what}: the Heartbeat counter restarted ({hb['Counter'][0]})")
    link.send("GetParam", Index=2)
    pv = link.wait_for("ParamValue", "GetParam heartbeat_ms", match=lambda s: s["Index"][0] == 2)
    check(pv["Value"][0] == 50, f"{what}: heartbeat_ms = {pv['Value'][0]} after the reset (RAM slots kept)")
    return hb


def ask_diag(link, page):
    link.send("DiagRequest", Page=page)
    return link.wait_for("Diag", f"DiagRequest page {page}", match=lambda s: s["Page"][0] == page)


def run():
    can, formats = load_modules()
    if not os.path.exists(DBC):
        raise Fail(f"{DBC} missing")
    proto = Protocol(formats, DBC)

    ref = host_sim_reference()
    ref_speed = ref["estimated_speed_mm_s"]
    print(f"host-sim: {VOLTAGE_V:.0f} V {FREQ_HZ:.0f} Hz {RUN_S:.0f} s, no sensor: estimated speed "
          f"{ref_speed:.3f} mm/s over its last {ref['window_s']:.0f} s ({elapsed():.2f} s)")

    qemu = Qemu()
    link = None
    try:
        sym = symbols("qemu_diag", "qemu_pwm_applied", "qemu_pwm_on", "__noinit_end")
        up_s = qemu.wait_adapter()
        print(f"boot: the SLCAN adapter answered V {up_s:.2f} s after QEMU started")
        link = Link(can, proto, qemu.port)

        # -- the SLCAN adapter (V, N; python-can sent C S6 O O) --
        hw, sw = link.bus.get_version(timeout=REPLY_TIMEOUT_S)
        check((hw, sw) == (20, 1), f"SLCAN V: hardware {hw}, software {sw} (V2001)")
        serial = link.bus.get_serial_number(timeout=REPLY_TIMEOUT_S)
        check(serial == "QEMU", f"SLCAN N: serial {serial!r}")

        # -- the node is up --
        # (the bootloader's, State 5, come first when the adapter opens in
        # its window: the application's is the one this waits for)
        hb = link.wait_for("Heartbeat", "first heartbeat after boot", match=lambda s: s["State"][0] != 5)
        boot_s = time.monotonic() - qemu.started
        state = hb["State"][2] or str(hb["State"][0])
        print(f"boot: first Heartbeat {boot_s:.2f} s after QEMU started (state {state}, "
              f"faults 0x{hb['Faults'][0]:04x})")
        check(state == "Idle", f"Heartbeat state {state} after boot")

        # -- the accelerometer left on (sensor_mode 1, the default): the board's
        # motion input is a constant mid-scale, a dead sensor, which the firmware
        # must flag (sensor-fault, 0x0800) and then estimate from the model alone --
        link.send("GetParam", Index=3)  # status_ms: the virtual clock of this test
        pv = link.wait_for("ParamValue", "GetParam status_ms", match=lambda s: s["Index"][0] == 3)
        check(pv["Value"][0] == STATUS_MS, f"status_ms = {pv['Value'][0]}")

        # -- bad commands are rejected, and change nothing --
        link.send("SetDrive", Voltage_V=VOLTAGE_V, Frequency_Hz=400.0, RampTime_ms=0)
        kind, reason = link.expect_answer("SetDrive", "SetDrive 400 Hz")
        check((kind, reason) == ("reject", "OutOfRange"), f"SetDrive 400 Hz (> f_max): {kind} {reason}")
        ident, data = proto.encode("SetDrive", Voltage_V=VOLTAGE_V, Frequency_Hz=FREQ_HZ, RampTime_ms=0)
        link.send_raw(ident, data[:5])
        kind, reason = link.expect_answer("SetDrive", "SetDrive of 5 bytes")
        check((kind, reason) == ("reject", "BadLength"), f"SetDrive of 5 bytes: {kind} {reason}")
        hb = link.wait_for("Heartbeat", "heartbeat after the rejects")
        check(hb["State"][2] == "Idle", f"still {hb['State'][2]} after the rejects")
        check(hb["LastReject"][2] == "BadLength", f"Heartbeat LastReject {hb['LastReject'][2]}")

        # -- the drive --
        link.send("SetDrive", Voltage_V=VOLTAGE_V, Frequency_Hz=FREQ_HZ, RampTime_ms=0)
        kind, reason = link.expect_answer("SetDrive", "SetDrive 150 V 250 Hz")
        check(kind == "ack", f"SetDrive {VOLTAGE_V:.1f} V {FREQ_HZ:.2f} Hz: {kind} {reason or ''}".strip())
        link.keepalive = True
        link.send("Enable", Run="Run", ClearFaults=0)
        link.statuses = []
        kind, reason = link.expect_answer("Enable", "Enable")
        check(kind == "ack", f"Enable Run: {kind} {reason or ''}".strip())

        # -- RUN_S of virtual time, counted in Status frames --
        n_status = int(round(RUN_S * 1000 / STATUS_MS))
        t_run = time.monotonic()
        deadline = t_run + WALL_LIMIT_S - elapsed()
        while len(link.statuses) < n_status and time.monotonic() < deadline:
            link.poll(0.05)
        run_wall = time.monotonic() - t_run
        if len(link.statuses) < n_status:
            raise Fail(f"only {len(link.statuses)} of {n_status} Status frames in {run_wall:.1f} s wall")
        print(f"run: {RUN_S:.0f} s virtual ({n_status} Status frames) in {run_wall:.2f} s wall "
              f"({RUN_S / run_wall:.2f} virtual s per wall s)")
        last = link.statuses[n_status - 1]
        hb = link.heartbeat
        why = (f" (last Heartbeat: {hb['State'][2]}, faults 0x{hb['Faults'][0]:04x} = "
               f"{proto.fault_names(hb['Faults'][0])})" if hb else "")
        check(abs(last["Voltage_V"] - VOLTAGE_V) < 0.05 and abs(last["Frequency_Hz"] - FREQ_HZ) < 0.005,
              f"Status ramped to {last['Voltage_V']:.1f} V {last['Frequency_Hz']:.2f} Hz"
              + ("" if abs(last["Voltage_V"] - VOLTAGE_V) < 0.05 else why))
        reached = next(i for i, s in enumerate(link.statuses)
                       if abs(s["Voltage_V"] - VOLTAGE_V) < 0.05 and abs(s["Frequency_Hz"] - FREQ_HZ) < 0.005)
        print(f"  ramp: setpoint reached after {reached * STATUS_MS} ms virtual")
        hb = link.wait_for("Heartbeat", "heartbeat while running")
        check(hb["State"][2] == "Running", f"Heartbeat state {hb['State'][2]} while running")
        check(hb["Faults"][0] & 0x0800 != 0,
              f"the flat motion input flagged: Heartbeat faults 0x{hb['Faults'][0]:04x} (sensor-fault 0x0800)")
        # the outputs, as the board keeps them (hal_pwm.h in memory)
        duties = set()
        for _ in range(4):
            a, b = qemu.read_words(sym["qemu_pwm_applied"], 2)
            duties.add((a & 0xFFFF, a >> 16, b & 0xFFFF, b >> 16))
            link.poll(0.02)
        on = qemu.read_words(sym["qemu_pwm_on"], 1)[0] & 0xFF
        check(on == 1 and len(duties) > 1,
              f"outputs enabled, duties moving ({len(duties)} distinct of 4 samples, "
              f"legs A/B beam 0 e.g. {sorted(duties)[0][0]}/{sorted(duties)[0][2]})")
        window = link.statuses[n_status - int(round(WINDOW_S * 1000 / STATUS_MS)):n_status]
        speed = sum(s["EstSpeed_mm_s"] for s in window) / len(window)
        amp = sum(s["EstAmplitude_um"] for s in window) / len(window)
        dev = abs(speed - ref_speed) / abs(ref_speed)
        print(f"  estimate over the last {WINDOW_S:.0f} s: speed {speed:.3f} mm/s (host-sim "
              f"{ref_speed:.3f}), amplitude {amp:.2f} um (host-sim {ref['observer_amplitude_um']:.2f})")
        check(dev <= SPEED_TOL, f"estimated speed within {SPEED_TOL:.0%} of host-sim ({dev:.2%})")

        # -- stop --
        link.keepalive = False
        link.send("Enable", Run="Stop", ClearFaults=0)
        kind, reason = link.expect_answer("Enable", "Enable Stop")
        check(kind == "ack", f"Enable Stop: {kind} {reason or ''}".strip())
        hb = link.wait_for("Heartbeat", "Idle after the stop", match=lambda s: s["State"][2] == "Idle")
        on = qemu.read_words(sym["qemu_pwm_on"], 1)[0] & 0xFF
        check(on == 0, "ramped down to Idle, outputs disabled")

        # -- the board: tick source and rate, overruns (qemu_board.h, qemu_diag) --
        magic, source, hz, ticks, overruns, wd_limit, unheard, ore = qemu.read_words(sym["qemu_diag"], 8)
        check(magic == 0x51444941, "qemu_diag block valid")
        print(f"board: tick source {['none', 'TIM2', 'SysTick'][source] if source < 3 else source}, "
              f"{hz} Hz, {ticks} ticks ({ticks / (time.monotonic() - qemu.started):.0f} per wall s), "
              f"watchdog {wd_limit} ticks, USART overruns {ore}")
        check(source == 1 and hz == 40000, "the tick is TIM2's update interrupt at 40000 Hz")
        check(overruns == 0, f"no tick overruns ({overruns})")

        # -- a saved configuration, a stuck main loop, the watchdog, the reset --
        link.send("SetParam", Index=2, Value=50)     # heartbeat_ms
        pv = link.wait_for("ParamValue", "SetParam heartbeat_ms", match=lambda s: s["Index"][0] == 2)
        check(pv["Value"][0] == 50, f"heartbeat_ms = {pv['Value'][0]}")
        link.send("ConfigCommand", Action="Save")
        kind, reason = link.expect_answer("ConfigCommand", "ConfigCommand Save")
        check(kind == "ack", f"ConfigCommand Save: {kind} {reason or ''}".strip())
        # Diag before: a power-on, the tick from TIM2, nothing lost
        d = ask_diag(link, 0)
        check(d["FaultException"][0] == 255, f"Diag before the resets: no fault record ({d})")
        d = ask_diag(link, 4)
        check(d["TickRunning"][0] == 1 and d["WatchdogOk"][0] == 1 and d["MainLoopStalled"][0] == 0,
              f"Diag Run page: tick running, watchdog ok ({d})")
        # the tick interrupt stops (the main loop runs on)
        link.bus._write("!T")
        t_stop = time.monotonic()
        wait_reset(link, proto, t_stop, "tick interrupt masked (SLCAN !T)")
        d = ask_diag(link, 0)
        print(f"  Diag after it: reset cause {proto.value_name('Diag', 'ResetCause', d['ResetCause'][0])}, "
              f"exception {d['FaultException'][0]}, PC 0x{d['FaultPC'][0]:08x}")
        check(d["ResetCause"][0] == 2 and d["FaultException"][0] == 0,
              "Diag: the reset was the emulated watchdog (HardFault, exception 0)")
        d = ask_diag(link, 1)
        check(d["ClockSource"][0] == 3, f"Diag: clock source Fixed ({d['ClockSource'][0]})")
        magic, source, hz, ticks, overruns, wd_limit, unheard, ore = qemu.read_words(sym["qemu_diag"], 8)
        check(source == 2 and hz == 40000,
              f"after the reset the tick runs from SysTick at {hz} Hz (TIM2's origin moved, hal_tick.c)")

        # the main loop stuck (the tick running, on SysTick now)
        stuck_s = stick_main_loop(qemu, sym["__noinit_end"] - 4)
        wait_reset(link, proto, time.monotonic(), f"main loop stuck (thread mode, after {stuck_s:.2f} s of tries)")
        magic, source, hz, ticks, overruns, wd_limit, unheard, ore = qemu.read_words(sym["qemu_diag"], 8)
        check(source == 2 and hz == 40000, f"the tick runs from SysTick at {hz} Hz")
        print(f"frames received: {dict(sorted(link.counts.items()))}")
    finally:
        if link is not None:
            link.close()
        qemu.stop()


def main():
    try:
        run()
    except Fail as e:
        print(f"FAIL: qemu-netduinoplus2 end-to-end: {e} ({elapsed():.1f} s)")
        return 1
    except Exception as e:  # a test bug or an environment problem: still one line
        import traceback
        traceback.print_exc()
        print(f"FAIL: qemu-netduinoplus2 end-to-end: {type(e).__name__}: {e} ({elapsed():.1f} s)")
        return 1
    print(f"PASS: qemu-netduinoplus2 end-to-end ({elapsed():.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
