#!/usr/bin/python3
"""The checks of tests/qemu/test_qemu_update.sh, made with python-can over
the QEMU board's SLCAN adapter (USART1 on a TCP port, socket://) and decoded
with firmware/proto/feeder.dbc through canmatrix, as tests/qemu/test_qemu_e2e.py
does. The flashing stays `feederctl flash` (the shell script); QEMU's
chardev takes one client at a time, so this connects, checks, disconnects.

  qemu_update_check.py --port P --node N [expectations...]
  qemu_update_check.py --serve     (one such argument list per line of stdin,
                                    each answered by its lines and "@@rc N")

Waits (up to --wait-s wall seconds) for the application's Heartbeat (not the
bootloader's, State 5), reopening the adapter as a reset closes it; then
asks and checks, printing one line per check:
  --version V            DeviceInfo pages 1-2: the firmware version
  --wait-version V       first reconnect until version V answers (another
                         image, on trial, may answer before it is reset)
  --running A|B          DeviceInfo pages 7-8: that slot runs
  --slot X=STATE[:VER]   pages 7-8 / 9-12: slot X's state (empty invalid
                         pending trial confirmed rejected) and header version
  --param IDX=VAL        GetParam IDX answers VAL (ParamValue)
  --set-id ID            DeviceInfo pages 5-6: a stored set runs with this
                         id (SetStored 1; its CRC printed)
  --set-crc CRC          ... and this payload CRC
  --reset-reported       Heartbeat faults 0x0080 (last reset by watchdog or
                         CPU fault) and Diag page 0: the reset cause
  --print-tick           print "tick_hz N" (DeviceInfo page 0) for the caller
  --key-id HEX           DeviceInfo pages 13-14: the board's key id (16 hex
                         digits, as mkimage key-id prints it), a key present
  --security-counter N   page 14: the board's minimum security counter
Exit status 0 when every check held, 1 otherwise (each failure printed).
"""
import argparse
import contextlib
import io
import os
import sys
import time
from decimal import Decimal

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
DBC = os.path.join(ROOT, "firmware", "proto", "feeder.dbc")
# DeviceInfo SlotXState (the DBC's comment of SlotAState, docs/protocol.md)
SLOT_STATES = ["empty", "invalid", "pending", "trial", "confirmed", "rejected"]
BOOTLOADER_STATE = 5


class Fail(Exception):
    pass


_DB = None


def load_db():
    """python-can and the DBC, loaded once per process (--serve keeps them)."""
    global _DB
    if _DB is None:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            import canmatrix.formats
            _DB = canmatrix.formats.loadp_flat(DBC)
    return _DB


class Node:
    def __init__(self, port, node, wait_s):
        import can
        self.db = load_db()
        self.can, self.node = can, node
        self.by_cmd = {f.arbitration_id.id & 0x1F: f for f in self.db.frames}
        self.bus = None
        t0 = time.monotonic()
        hb = None
        # the adapter drops what comes before the firmware enabled USART1, and
        # a reset closes the channel: open (C S6 O O) and reopen until the
        # application's Heartbeat comes
        while hb is None and time.monotonic() - t0 < wait_s:
            try:
                if self.bus is None:
                    self.bus = can.Bus(interface="slcan", channel=f"socket://127.0.0.1:{port}",
                                       bitrate=500000, sleep_after_open=0)
                else:
                    self.bus.open()
            except Exception:  # not listening yet (QEMU starting)
                self.bus = None
                time.sleep(0.2)
                continue
            hb = self.wait("Heartbeat", 0.5, lambda s: s["State"][0] != BOOTLOADER_STATE, fail=False)
        if hb is None:
            self.close()
            raise Fail(f"no Heartbeat of the application of node {node} within {wait_s:.0f} s wall")
        self.heartbeat = hb
        print(f"  python-can: slcan socket://127.0.0.1:{port}: node {node}'s application answers "
              f"({time.monotonic() - t0:.1f} s): {hb['State'][2]}, faults 0x{hb['Faults'][0]:04x}")

    def close(self):
        if self.bus is not None:
            self.bus.shutdown()
            self.bus = None

    def send(self, name, **phys):
        f = self.db.frame_by_name(name)
        raw = {s.name: int(s.phys2raw(Decimal(str(phys.pop(s.name, 0))))) for s in f.signals}
        if phys:
            raise ValueError(f"{name}: no signals {sorted(phys)}")
        ident = (self.node << 5) | (f.arbitration_id.id & 0x1F)
        self.bus.send(self.can.Message(arbitration_id=ident, data=bytes(f.encode(raw)), is_extended_id=False))

    def decode(self, msg):
        if msg.is_extended_id or msg.is_remote_frame or (msg.arbitration_id >> 5) != self.node:
            return None, None
        f = self.by_cmd.get(msg.arbitration_id & 0x1F)
        if f is None or len(msg.data) != f.size:
            return None, None
        out = {}
        for k, v in f.decode(bytes(msg.data)).items():
            named = v.named_value if isinstance(getattr(v, "named_value", None), str) else None
            out[k] = (int(v.raw_value), float(v.phys_value), named)
        return f.name, out

    def wait(self, want, timeout, match=None, fail=True):
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            msg = self.bus.recv(min(0.05, max(0.0, deadline - time.monotonic())))
            if msg is None:
                continue
            name, sig = self.decode(msg)
            if name == "Heartbeat":
                self.heartbeat = sig
            if name == want and (match is None or match(sig)):
                return sig
        if fail:
            raise Fail(f"no {want} from node {self.node} within {timeout:.0f} s wall")
        return None

    def ask(self, request, answer, key, value, timeout=5.0, **phys):
        """request, then the answer whose `key` signal is `value` (resent once:
        QEMU's USART loses bytes under load)."""
        for attempt in range(2):
            self.send(request, **phys)
            sig = self.wait(answer, timeout / 2, lambda s: s[key][0] == value, fail=attempt == 1)
            if sig is not None:
                return sig
        raise Fail("unreachable")

    def info(self, page):
        return self.ask("InfoRequest", "DeviceInfo", "Page", page, Page=page)

    def text(self, pages, prefix):
        s = b""
        for p in pages:
            sig = self.info(p)
            for k in sorted((k for k in sig if k.startswith(prefix)), key=lambda k: int(k[len(prefix):])):
                s += bytes([sig[k][0]])
        return s.split(b"\0", 1)[0].decode(errors="replace")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--port", type=int, required=True)
    ap.add_argument("--node", type=int, default=1)
    ap.add_argument("--wait-s", type=float, default=60.0)
    ap.add_argument("--version")
    ap.add_argument("--wait-version")
    ap.add_argument("--running", choices="AB")
    ap.add_argument("--slot", action="append", default=[])
    ap.add_argument("--param", action="append", default=[])
    ap.add_argument("--set-id", type=lambda s: int(s, 0))
    ap.add_argument("--set-crc", type=lambda s: int(s, 0))
    ap.add_argument("--reset-reported", action="store_true")
    ap.add_argument("--print-tick", action="store_true")
    ap.add_argument("--key-id")
    ap.add_argument("--security-counter", type=int)
    a = ap.parse_args(argv)
    failures = []

    def check(cond, what):
        print(f"  {'ok  ' if cond else 'FAIL'} {what}")
        if not cond:
            failures.append(what)

    deadline = time.monotonic() + a.wait_s
    seen = set()
    while True:
        try:
            n = Node(a.port, a.node, max(1.0, deadline - time.monotonic()))
        except Fail as e:
            print(f"FAIL: {e}")
            return 1
        if a.wait_version is None:
            break
        # another image may answer first (the stalling one, on trial, until
        # the watchdog resets it): the one wanted is the one with this version
        try:
            v = n.text((1, 2), "VersionChar")
        except Fail as e:
            v = f"no answer ({e})"
        if v == a.wait_version:
            break
        if v not in seen:
            seen.add(v)
            print(f"  version '{v}' answers (heartbeat faults 0x{n.heartbeat['Faults'][0]:04x}): "
                  f"waiting for '{a.wait_version}'")
        n.close()
        if time.monotonic() > deadline:
            print(f"FAIL: no version '{a.wait_version}' within {a.wait_s:.0f} s wall")
            return 1
        time.sleep(0.3)
    try:
        id0 = n.info(0)
        check(id0["Mode"][0] == 0, f"DeviceInfo page 0: the application answers (Mode {id0['Mode'][0]}), "
              f"board id {id0['BoardId'][0]}, tick {id0['TickRate_Hz'][0]} Hz")
        if a.print_tick:
            print(f"tick_hz {id0['TickRate_Hz'][0]}")
        if a.version is not None:
            v = n.text((1, 2), "VersionChar")
            check(v == a.version, f"DeviceInfo pages 1-2: version '{v}' (want '{a.version}')")
        slots = {}
        for x, page in (("A", 7), ("B", 8)):
            s = n.info(page)
            st = s[f"Slot{x}State"][0]
            slots[x] = {"state": SLOT_STATES[st] if st < len(SLOT_STATES) else str(st),
                        "running": s[f"Slot{x}Running"][0], "writable": s[f"Slot{x}Writable"][0],
                        "target": s[f"Slot{x}UpdateTarget"][0], "crc": s[f"Slot{x}BodyCrc"][0],
                        "version": n.text((9, 10) if x == "A" else (11, 12), f"Slot{x}VerChar")}
            d = slots[x]
            print(f"  slot {x} (pages {page}, {9 if x == 'A' else 11}-{10 if x == 'A' else 12}): {d['state']}, "
                  f"version '{d['version']}', CRC 0x{d['crc']:08X}, running {d['running']}, "
                  f"writable {d['writable']}, update target {d['target']}")
        if a.running:
            other = "B" if a.running == "A" else "A"
            check(slots[a.running]["running"] == 1 and slots[other]["running"] == 0,
                  f"slot {a.running} runs (running bits A {slots['A']['running']}, B {slots['B']['running']})")
        for spec in a.slot:
            x, _, want = spec.partition("=")
            state, _, ver = want.partition(":")
            d = slots[x]
            check(d["state"] == state, f"slot {x}: state {d['state']} (want {state})")
            if ver:
                check(d["version"] == ver, f"slot {x}: header version '{d['version']}' (want '{ver}')")
        for spec in a.param:
            idx, _, val = spec.partition("=")
            pv = n.ask("GetParam", "ParamValue", "Index", int(idx), Index=int(idx))
            check(pv["Value"][0] == int(val), f"GetParam {idx}: {pv['Value'][0]} (want {val})")
        if a.set_id is not None or a.set_crc is not None:
            p5, p6 = n.info(5), n.info(6)
            print(f"  DeviceInfo page 5-6: SetStored {p5['SetStored'][0]}, StoredState {p5['StoredState'][0]}, "
                  f"SetId 0x{p5['SetId'][0]:08X}, SetCrc 0x{p6['SetCrc'][0]:08X}, "
                  f"resonance {p6['Resonance_Hz'][1]:.2f} Hz")
            check(p5["SetStored"][0] == 1 and p5["BootFallback"][0] == 0, "the stored coefficient set runs")
            if a.set_id is not None:
                check(p5["SetId"][0] == a.set_id, f"set id 0x{p5['SetId'][0]:08X} (want 0x{a.set_id:08X})")
            if a.set_crc is not None:
                check(p6["SetCrc"][0] == a.set_crc, f"set CRC 0x{p6['SetCrc'][0]:08X} (want 0x{a.set_crc:08X})")
        if a.key_id is not None or a.security_counter is not None:
            p13, p14 = n.info(13), n.info(14)
            kid = bytes([p13[f"KeyId{i}"][0] for i in range(7)] + [p14["KeyId7"][0]]).hex()
            ctr = p14["SecurityCounter"][0]
            print(f"  DeviceInfo pages 13-14: key id {kid}, key present {p14['KeyPresent'][0]}, "
                  f"security counter {ctr}")
            if a.key_id is not None:
                check(kid == a.key_id.lower() and p14["KeyPresent"][0] == 1, f"key id {kid} (want {a.key_id})")
            if a.security_counter is not None:
                check(ctr == a.security_counter, f"security counter {ctr} (want {a.security_counter})")
        if a.reset_reported:
            faults = n.heartbeat["Faults"][0]
            check(faults & 0x0080 != 0, f"Heartbeat faults 0x{faults:04x}: 0x0080 last reset by watchdog or CPU fault")
            d = n.ask("DiagRequest", "Diag", "Page", 0, Page=0)
            cause = d["ResetCause"][2] or str(d["ResetCause"][0])
            check(cause in ("Watchdog", "HardFault"), f"Diag page 0: reset cause {cause}, "
                  f"exception {d['FaultException'][0]}")
    except Fail as e:
        check(False, str(e))
    finally:
        n.close()
    return 1 if failures else 0


def serve():
    """--serve: one check per line of stdin (the arguments above, shell-quoted),
    its lines on stdout, then "@@rc N" (its exit status): python-can and the
    DBC are loaded once for all of a test's checks, not once per check (about
    1 s each, which the QEMU board under test burns a core through)."""
    import shlex
    load_db()
    for line in sys.stdin:
        try:
            rc = main(shlex.split(line))
        except SystemExit as e:  # argparse's errors
            rc = e.code if isinstance(e.code, int) else 2
        print(f"@@rc {rc}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(serve() if sys.argv[1:] == ["--serve"] else main())
