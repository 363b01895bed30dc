#!/usr/bin/python3
"""firmware/proto/feeder.dbc against the firmware's own codec.

Loads the DBC with canmatrix (Debian's python3-canmatrix) and fails on any
warning or error it logs. Then, through build/host/tests/protocol/proto-tool
(firmware/app/protocol.c as a line filter):
  - the same messages: names, identifiers (node 1: 32 + cmd), lengths,
    signal names, standard identifiers;
  - the value tables: State and Reason as the firmware's enumerations
    (host-sim's names), the parameter Index as cfg_describe();
  - every message, at its signals' edges and at random values: encoded by
    canmatrix and decoded by the firmware, and encoded by the firmware and
    decoded by canmatrix, give the same values and the same bytes; the
    firmware's frame for node N is the DBC's identifier moved to node N;
  - a multiplexed message (Diag; TransferControl by Op): every page, with
    its own signals, both ways; the DiagPage, ResetCause, ClockSource and CanState tables as the
    firmware's numbering;
  - every other length is refused by the firmware (BadLength);
  - SetSpeed, SetAmplitude, StatusExt (scales, the Mode table,
    StatusExt's reserved bits and Mode 3 refused: BadValue);
  - DeviceInfo (multiplexed the same way, pages 0..14) and InfoRequest; the
    InfoPage, StoredState and ConfigCommand Action tables;
  - BootCommand (its Action and Form tables, a Form other than 0 and 10
    refused), DeviceInfo's
    BoardId, Mode and slot pages (the slot State table as hal_image_state,
    a state 6/7 and flag bits 6-7 refused), Heartbeat State 5 Bootloader,
    the reasons NoImage, SlotReadOnly, NotConfirmed, Signature and
    SecurityCounter; the key and security pages (13, 14);

Run from anywhere with Debian's python (the #! line). Exits 0 if all pass.
"""
import decimal
import logging
import os
import random
import re
import subprocess
import sys

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
DBC = os.path.join(ROOT, "firmware", "proto", "feeder.dbc")
TOOL = os.path.join(ROOT, "build", "host", "tests", "protocol", "proto-tool")
SAMPLES = 300
# signals that take only their value table's values
TABLE_ONLY = {"Form"}

try:
    import canmatrix.formats
except ImportError:
    print("FAIL: canmatrix missing: apt-get install python3-canmatrix (and run with /usr/bin/python3)")
    sys.exit(1)


class Records(logging.Handler):
    def __init__(self):
        super().__init__(level=logging.WARNING)
        self.records = []

    def emit(self, record):
        self.records.append(record)


def camel(words):
    """'out-of-range' -> 'OutOfRange' (host-sim's names vs the DBC's)."""
    return "".join(w.capitalize() for w in words.split("-"))


class Tool:
    def __init__(self):
        if not os.access(TOOL, os.X_OK):
            raise RuntimeError(f"{TOOL} not built (make {os.path.relpath(TOOL, ROOT)})")
        self.p = subprocess.Popen([TOOL], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)

    def ask(self, line):
        self.p.stdin.write(line + "\n")
        self.p.stdin.flush()
        return self.p.stdout.readline().strip()

    def listing(self):
        self.p.stdin.write("list\n")
        self.p.stdin.flush()
        out = []
        for line in self.p.stdout:
            line = line.strip()
            if line == "end":
                return out
            out.append(line.split())
        raise RuntimeError("proto-tool ended early")

    def close(self):
        self.p.stdin.close()
        self.p.wait(timeout=5)


failures = 0


def check(cond, what):
    global failures
    if not cond:
        failures += 1
        print(f"FAIL: {what}")
    return cond


def raw_range(sig):
    """The raw integer range the DBC gives a signal ([min|max] physical)."""
    lo = int((decimal.Decimal(sig.min) - sig.offset) / sig.factor)
    hi = int((decimal.Decimal(sig.max) - sig.offset) / sig.factor)
    return lo, hi


def mux_groups(f, sigs):
    """[(mux value or None, the signals active then, in the listing's order)]."""
    if not f.is_multiplexed:
        return [(None, list(sigs))]
    vals = sorted({s.mux_val for s in f.signals if s.mux_val is not None})
    return [(v, [n for n in sigs if f.signal_by_name(n).is_multiplexer or f.signal_by_name(n).mux_val in (None, v)])
            for v in vals]


def main():
    rec = Records()
    logging.getLogger().addHandler(rec)
    logging.getLogger().setLevel(logging.INFO)
    db = canmatrix.formats.loadp_flat(DBC)
    problems = [f"{r.name}: {r.getMessage()}" for r in rec.records]
    check(not problems, f"canmatrix logged problems loading the DBC: {problems}")
    check(db is not None and len(db.frames) > 0, "the DBC has messages")
    # canmatrix skips a line it can not parse without a word: every BO_ and
    # SG_ line of the file must have become a message or a signal
    text = open(DBC, encoding="iso-8859-1").read()
    n_bo = len(re.findall(r"^BO_ ", text, re.M))
    n_sg = len(re.findall(r"^ SG_ ", text, re.M))
    check(n_bo == len(db.frames), f"{n_bo} BO_ lines, {len(db.frames)} messages loaded")
    check(n_sg == sum(len(f.signals) for f in db.frames),
          f"{n_sg} SG_ lines, {sum(len(f.signals) for f in db.frames)} signals loaded")

    tool = Tool()
    listing = tool.listing()
    msgs = {l[1]: (int(l[2]), int(l[3]), l[4:]) for l in listing if l[0] == "msg"}
    params = {int(l[1]): l[2] for l in listing if l[0] == "param"}
    states = {int(l[1]): l[2] for l in listing if l[0] == "state"}
    reasons = {int(l[1]): l[2] for l in listing if l[0] == "reason"}

    # the documented names must be there
    for name in ("Heartbeat", "SetDrive", "Enable", "Status", "CommandReject", "GetParam", "SetParam",
                 "ParamValue", "DiagRequest", "Diag", "SweepStart", "SweepPoint", "SweepResult",
                 "TransferControl", "TransferData", "TransferAck",
                 "InfoRequest", "DeviceInfo", "BootCommand"):
        check(name in msgs, f"the codec has {name}")
    frames = {f.name: f for f in db.frames}
    check(set(frames) == set(msgs), f"same messages: DBC {sorted(frames)} codec {sorted(msgs)}")
    for name, (cmd, dlc, sigs) in msgs.items():
        f = frames.get(name)
        if not f:
            continue
        # node 1's, but NodeAssign: it exists at node 0 only
        node = 0 if name == "NodeAssign" else 1
        check(f.arbitration_id.id == (node << 5) | cmd,
              f"{name}: id 0x{f.arbitration_id.id:X} = ({node} << 5) | 0x{cmd:X}")
        check(not f.arbitration_id.extended, f"{name}: standard id")
        check(f.size == dlc, f"{name}: length {f.size} = {dlc}")
        check(sorted(s.name for s in f.signals) == sorted(sigs),
              f"{name}: signals {sorted(s.name for s in f.signals)} = {sorted(sigs)}")
        for s in f.signals:
            check(s.is_little_endian, f"{name}.{s.name}: little-endian")
    issue = {"Heartbeat": ["State", "Faults", "LastReject"], "SetDrive": ["Voltage_V", "Frequency_Hz", "RampTime_ms"],
             "Enable": ["Run", "ClearFaults"],
             "Status": ["Voltage_V", "Frequency_Hz", "EstAmplitude_um", "EstSpeed_mm_s"],
             "CommandReject": ["Command", "Reason"]}
    for name, sigs in issue.items():
        if name in frames:
            have = {s.name for s in frames[name].signals}
            check(set(sigs) <= have, f"{name} has {sigs}")
    # the documented scales
    scale = {("SetDrive", "Voltage_V"): "0.1", ("SetDrive", "Frequency_Hz"): "0.01", ("Status", "Voltage_V"): "0.1",
             ("Status", "Frequency_Hz"): "0.01", ("Status", "EstAmplitude_um"): "0.01",
             ("Status", "EstSpeed_mm_s"): "0.01",
             # the identification sweep (firmware/app/sweep.h)
             ("SweepStart", "F0_Hz"): "0.01", ("SweepStart", "F1_Hz"): "0.01", ("SweepStart", "Step_Hz"): "0.01",
             ("SweepStart", "Dwell_ms"): "4", ("SweepStart", "Voltage_V"): "0.5",
             ("SweepPoint", "Frequency_Hz"): "0.01", ("SweepPoint", "Gain_m_s2_per_V"): "0.00001",
             ("SweepPoint", "Phase_deg"): "0.01", ("SweepPoint", "Voltage_V"): "0.5",
             ("SweepResult", "Resonance_Hz"): "0.01", ("SweepResult", "PeakGain_m_s2_per_V"): "0.001",
             ("SweepResult", "CrossOffset_Hz"): "0.1"}
    for (m, s), fac in scale.items():
        sig = frames[m].signal_by_name(s)
        check(sig.factor == decimal.Decimal(fac), f"{m}.{s}: factor {sig.factor} = {fac}")
    check(frames["Status"].signal_by_name("EstSpeed_mm_s").is_signed, "EstSpeed_mm_s is signed")
    check(frames["SweepPoint"].signal_by_name("Phase_deg").is_signed, "SweepPoint.Phase_deg is signed")
    check(frames["SweepResult"].signal_by_name("CrossOffset_Hz").is_signed, "SweepResult.CrossOffset_Hz is signed")
    check(frames["SweepPoint"].signal_by_name("Gain_m_s2_per_V").size == 24, "SweepPoint.Gain: 24 bits")
    check(dict(frames["SweepResult"].signal_by_name("AbortReason").values) ==
          {0: "None", 1: "Stop", 2: "Fault", 3: "HostTimeout", 4: "AccelerationLimit", 5: "Sensor"},
          "SweepResult.AbortReason table as sweep.h's SWEEP_REASON_*")

    # value tables
    st = frames["Heartbeat"].signal_by_name("State").values
    check({k: v for k, v in st.items()} == {k: camel(v) for k, v in states.items()},
          f"State table {st} = firmware {states}")
    want_reasons = {k: camel(v) for k, v in reasons.items() if k}
    want_reasons[0] = "None"
    for m, s in (("CommandReject", "Reason"), ("Heartbeat", "LastReject")):
        vals = frames[m].signal_by_name(s).values
        check(dict(vals) == want_reasons, f"{m}.{s} table {vals} = firmware {want_reasons}")
    for m in ("GetParam", "SetParam", "ParamValue"):
        vals = frames[m].signal_by_name("Index").values
        check(dict(vals) == params, f"{m}.Index table = cfg_describe {params}")
    cmd_names = {cmd: name for name, (cmd, _, _) in msgs.items()}
    for m in ("CommandReject", "CommandAck"):
        vals = frames[m].signal_by_name("Command").values
        check(dict(vals) == cmd_names, f"{m}.Command table {vals} = {cmd_names}")
    # Diag: multiplexed by Page, one group per page, and its tables
    diag = frames.get("Diag")
    if check(diag is not None and diag.is_multiplexed, "Diag is multiplexed"):
        pages = {v for v, _ in mux_groups(diag, msgs["Diag"][2])}
        check(pages == {0, 1, 2, 3, 4}, f"Diag pages {sorted(pages)}")
        tables = {"Page": {0: "Reset", 1: "Timing", 2: "Can", 3: "Queues", 4: "Run"},
                  "ResetCause": {0: "PowerOn", 1: "Watchdog", 2: "HardFault", 3: "Software", 4: "Other"},
                  "ClockSource": {0: "Crystal", 1: "InternalPll", 2: "Internal", 3: "Fixed"},
                  "CanState": {0: "ErrorActive", 1: "ErrorWarning", 2: "ErrorPassive", 3: "BusOff", 4: "Stopped"}}
        for s, want in tables.items():
            vals = dict(diag.signal_by_name(s).values)
            check(vals == want, f"Diag.{s} table {vals} = {want}")
        check(dict(frames["DiagRequest"].signal_by_name("Page").values) == tables["Page"], "DiagRequest.Page table")
    # the block transfer: TransferControl multiplexed by Op (Begin's and
    # Read's fields), its tables; TransferAck.Detail is a Reason
    tc = frames.get("TransferControl")
    if check(tc is not None and tc.is_multiplexed, "TransferControl is multiplexed by Op"):
        check({v for v, _ in mux_groups(tc, msgs["TransferControl"][2])} == {1, 5},
              "TransferControl: Begin and Read have fields")
        check(dict(tc.signal_by_name("Op").values) == {1: "Begin", 2: "End", 3: "Abort", 4: "Query", 5: "Read"},
              "TransferControl.Op table")
    ta = frames.get("TransferAck")
    if check(ta is not None, "the DBC has TransferAck"):
        check(dict(ta.signal_by_name("State").values) == {0: "Idle", 1: "Receiving", 2: "Complete", 3: "Error"},
              "TransferAck.State table (transfer_state)")
        check(dict(ta.signal_by_name("Detail").values) == want_reasons, "TransferAck.Detail table = the reasons")
        check(len(ta.signal_by_name("Error").values) == 9, "TransferAck.Error table: transfer_error 0..8")
    # DeviceInfo: multiplexed by Page (coefficient sets, image slots)
    info = frames.get("DeviceInfo")
    if check(info is not None and info.is_multiplexed, "DeviceInfo is multiplexed"):
        pages = {v for v, _ in mux_groups(info, msgs["DeviceInfo"][2])}
        check(pages == set(range(17)), f"DeviceInfo pages {sorted(pages)}")
        want = {0: "Identity", 1: "VersionA", 2: "VersionB", 3: "BoardA", 4: "BoardB", 5: "Set", 6: "SetCrc",
                7: "SlotA", 8: "SlotB", 9: "SlotAVersionA", 10: "SlotAVersionB", 11: "SlotBVersionA",
                12: "SlotBVersionB", 13: "Key", 14: "Security", 15: "SerialA", 16: "SerialB"}
        check(dict(info.signal_by_name("Page").values) == want, "DeviceInfo.Page table")
        check(dict(frames["InfoRequest"].signal_by_name("Page").values) == want, "InfoRequest.Page table")
        check(dict(info.signal_by_name("StoredState").values) == {0: "None", 1: "Valid", 2: "Active", 3: "Writing"},
              "DeviceInfo.StoredState table")
        check(info.signal_by_name("Resonance_Hz").factor == decimal.Decimal("0.01"), "Resonance_Hz in 0.01 Hz")
        # the slot state as hal_image_state, the mode
        slot_states = {0: "Empty", 1: "Invalid", 2: "Pending", 3: "OnTrial", 4: "Confirmed", 5: "Rejected"}
        for sname in ("SlotAState", "SlotBState"):
            check(dict(info.signal_by_name(sname).values) == slot_states, f"DeviceInfo.{sname} table")
        check(dict(info.signal_by_name("Mode").values) == {0: "Application", 1: "Bootloader"}, "DeviceInfo.Mode table")
        did = info.arbitration_id.id
        for data, what in (("0706000000000000", "slot state 6"), ("0740000000000000", "slot flag bit 6"),
                           ("0880000000000000", "slot flag bit 7"), ("0000000000000002", "mode 2"),
                           ("0E00000000000200", "security flag bit 1"), ("0E00000000000001", "security byte 7")):
            ans = tool.ask(f"decode {did} {data}")
            check(ans == "reject 10", f"DeviceInfo {what} ({data}): '{ans}' (want BadValue)")
    # NodeAssign: at node 0, multiplexed by Op, its table; reserved bytes
    # and an unknown Op refused by the codec
    na = frames.get("NodeAssign")
    if check(na is not None and na.is_multiplexed, "NodeAssign is multiplexed by Op"):
        check(na.arbitration_id.id == 0x01F, "NodeAssign is identifier 0x01F (node 0)")
        check(dict(na.signal_by_name("Op").values) == {1: "Select", 2: "Assign"}, "NodeAssign.Op table")
        check({v for v, _ in mux_groups(na, msgs["NodeAssign"][2])} == {1, 2}, "NodeAssign: Select and Assign")
        for data, what in (("0000000000000000", "op 0"), ("0300000000000000", "op 3"),
                           ("0200000000000501", "Assign's byte 7")):
            ans = tool.ask(f"decode 31 {data}")
            check(ans == "reject 10", f"NodeAssign {what} ({data}): '{ans}' (want BadValue)")
    # BootCommand, its Action and Form tables; a Form other than 0 and 0xA
    # refused by the codec
    bc = frames.get("BootCommand")
    if check(bc is not None, "the DBC has BootCommand"):
        check(dict(bc.signal_by_name("Action").values) == {1: "Reset", 2: "Stay", 3: "Rollback", 4: "Boot"},
              "BootCommand.Action table")
        check(dict(bc.signal_by_name("Form").values) == {0: "OneNode", 10: "AllNodes"}, "BootCommand.Form table")
        check(bc.arbitration_id.id == 32 + 0x0E, "BootCommand is cmd 0x0E")
        for data in ("10", "80", "F1", "B1", "91"):
            ans = tool.ask(f"decode {bc.arbitration_id.id} {data}")
            check(ans == "reject 10", f"BootCommand {data}: '{ans}' (want BadValue)")
    check(states.get(5) == "bootloader", f"Heartbeat State 5 is the bootloader: {states}")
    check(reasons.get(13) == "no-image" and reasons.get(14) == "slot-read-only", f"reasons 13, 14: {reasons}")
    check(reasons.get(15) == "not-confirmed" and reasons.get(16) == "signature" and
          reasons.get(17) == "security-counter", f"reasons 15..17: {reasons}")
    check(dict(frames["ConfigCommand"].signal_by_name("Action").values) ==
          {1: "Save", 2: "ResetDefaults", 3: "UseStoredCoeffs", 4: "UseBuiltinCoeffs"}, "ConfigCommand.Action table")
    check(frames["Heartbeat"].cycle_time == 100 and frames["Status"].cycle_time == 20,
          "cycle times 100 ms (Heartbeat), 20 ms (Status)")
    # the closed loop's messages, their scales and the Mode table
    for name in ("SetSpeed", "SetAmplitude", "StatusExt"):
        check(name in msgs and name in frames, f"the codec and the DBC have {name}")
    if all(n in frames for n in ("SetSpeed", "SetAmplitude", "StatusExt")):
        for m, sname, fac in (("SetSpeed", "Speed_mm_s", "0.01"), ("SetSpeed", "Frequency_Hz", "0.01"),
                              ("SetAmplitude", "Amplitude_um", "0.01"), ("SetAmplitude", "Frequency_Hz", "0.01"),
                              ("StatusExt", "Resonance_Hz", "0.01"), ("StatusExt", "MeasAmplitude_um", "0.01")):
            sig = frames[m].signal_by_name(sname)
            check(sig is not None and sig.factor == decimal.Decimal(fac), f"{m}.{sname}: factor {fac}")
        check(dict(frames["StatusExt"].signal_by_name("Mode").values) == {0: "OpenLoop", 1: "Speed", 2: "Amplitude"},
              "StatusExt.Mode table")
        check(frames["StatusExt"].cycle_time == 20, "StatusExt every 20 ms (with Status)")
        # reserved bits and a mode that does not exist are refused by the codec
        for data in ("0300000000000000",):  # every flag bit is assigned: only a mode that does not exist
            ans = tool.ask(f"decode {frames['StatusExt'].arbitration_id.id} {data}")
            check(ans == "reject 10", f"StatusExt {data}: '{ans}' (want BadValue)")

    # values both ways
    rnd = random.Random(4)
    compared = 0
    for name, (cmd, dlc, all_sigs) in sorted(msgs.items()):
        f = frames[name]
        for mux, sigs in mux_groups(f, all_sigs):
            compared += both_ways(tool, rnd, name, f, mux, sigs)
        # every other length is refused
        for n in range(9):
            if n != dlc:
                ans = tool.ask(f"decode {f.arbitration_id.id} {'00' * n}")
                check(ans == "reject 2", f"{name} with {n} bytes: '{ans}' (want BadLength)")
    tool.close()
    print(f"{compared} messages compared both ways over {len(msgs)} message types")
    if failures:
        print(f"FAIL: test_dbc: {failures} check(s) failed")
        return 1
    print("PASS: feeder.dbc loads in canmatrix without problems and agrees with the firmware's codec")
    return 0


def both_ways(tool, rnd, name, f, mux, sigs):
    """Samples of message f (for multiplexer value mux: its signals sigs)
    encoded by each side and decoded by the other; the number compared."""
    compared = 0
    active = [f.signal_by_name(n) for n in sigs]
    ranges = {s.name: raw_range(s) for s in active}
    if mux is not None:
        mux_name = next(s.name for s in active if s.is_multiplexer)
        ranges[mux_name] = (mux, mux)
    samples = [{n: lo for n, (lo, hi) in ranges.items()}, {n: hi for n, (lo, hi) in ranges.items()}]
    # a signal whose table lists its only values (BootCommand.Form: 0 or
    # 10) is sampled from its table
    only = {s.name: sorted(s.values) for s in active if s.name in TABLE_ONLY}
    for _ in range(SAMPLES):
        samples.append({n: rnd.choice(only[n]) if n in only else rnd.randint(lo, hi) for n, (lo, hi) in ranges.items()})
    for raw in samples:
        node = rnd.randint(0, 63)
        # from physical values: canmatrix scales (phys2raw) and packs
        # (its Frame.encode takes raw values, as of 0.9.5)
        phys = {s.name: decimal.Decimal(raw[s.name]) * s.factor + s.offset for s in active}
        data = bytes(f.encode({s.name: s.phys2raw(phys[s.name]) for s in active}))
        ans = tool.ask(f"decode {f.arbitration_id.id} {data.hex().upper()}")
        want = f"ok {f.arbitration_id.id >> 5} " + name + "".join(f" {n}={raw[n]}" for n in sigs)
        if not check(ans == want, f"{name} {raw}: canmatrix {data.hex()} -> firmware '{ans}', want '{want}'"):
            break
        # the firmware encodes (node N), canmatrix decodes (node 1's id)
        ans = tool.ask(f"encode {node} {name} " + " ".join(f"{n}={raw[n]}" for n in sigs))
        parts = ans.split()
        if not check(len(parts) == 3 and parts[0] == "ok", f"{name} {raw}: firmware encode '{ans}'"):
            break
        fid, fdata = int(parts[1]), bytes.fromhex(parts[2])
        check(fid == (node << 5) | (f.arbitration_id.id & 0x1F), f"{name} node {node}: id {fid}")
        check(fdata == data, f"{name} {raw}: firmware bytes {fdata.hex()} = canmatrix {data.hex()}")
        dec = f.decode(fdata)
        got = {n: int(d.raw_value) for n, d in dec.items()}
        check(got == raw, f"{name}: canmatrix decodes the firmware's frame as {got}, want {raw}")
        got_phys = {n: d.phys_value for n, d in dec.items()}
        check(got_phys == phys, f"{name}: physical {got_phys}, want {phys}")
        compared += 1
    return compared


if __name__ == "__main__":
    sys.exit(main())
