"""tests/lib/testlib.py - the Python tests' common part, and a few helpers
for the shell tests (tests/lib/lib.sh calls them as a command).

    sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "lib"))
    import testlib

  Checks(name)             check(cond, what) prints PASS/FAIL and counts;
                           end() prints "NAME: N passed, M failed (S s)" and
                           returns the exit status
  HostSim(args, ...)       host-sim --can slcan-tcp:127.0.0.1:0 --port-file:
                           .port once it listens; stop() -> (status, stdout)
  QemuBoard(extra, ...)    the qemu-netduinoplus2 board as `make qemu` boots
                           it, USART1 on a port the kernel chose (.port), the
                           monitor on a unix socket (monitor(cmd)), the gdb
                           stub on another (.gdb_path) if asked for
  wait_until(pred, s)      pred() every 20 ms until true or s seconds passed
  free_port()              a TCP port nothing listens on now

Nothing waits a fixed time: every wait ends when what it waits for is
there, or when its budget (generous: a loaded machine) is spent.

  feeder_now(log), feeder_wait(log, s)   the feeder's clock in host-sim's
                           --can-log, and a wait in it

As a command (for lib.sh): testlib.py free-port | qemu-port MONITOR |
monitor MONITOR COMMAND (the feeder's clock: feeder_clock.py now | wait).
Runs under Debian's /usr/bin/python3 and any other Python 3.
"""
import os
import re
import shutil
import socket
import subprocess
import sys
import tempfile
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
HOST_SIM = os.path.join(ROOT, "build", "host", "host-sim")
FEEDERCTL = os.path.join(ROOT, "build", "host", "feederctl")
QEMU_DIR = os.path.join(ROOT, "build", "qemu-netduinoplus2")
QEMU = os.environ.get("QEMU_SYSTEM_ARM", "qemu-system-arm")
WAIT_S = float(os.environ.get("TL_WAIT_S", "120"))


class Fail(Exception):
    """A check that ends the test (the tests that stop at the first)."""


class Checks:
    def __init__(self, name):
        self.name, self.passed, self.failed, self.t0 = name, 0, 0, time.monotonic()

    def check(self, cond, what):
        print(("PASS: " if cond else "FAIL: ") + what, flush=True)
        if cond:
            self.passed += 1
        else:
            self.failed += 1
        return bool(cond)

    def end(self):
        print(f"{self.name}: {self.passed} passed, {self.failed} failed ({time.monotonic() - self.t0:.1f} s)",
              flush=True)
        return 1 if self.failed else 0


def wait_until(pred, seconds=WAIT_S, alive=None):
    """pred() every 20 ms until it is true (returns its value) or seconds
    passed or alive() turned false (returns None)."""
    end = time.monotonic() + seconds
    while True:
        v = pred()
        if v:
            return v
        if time.monotonic() >= end or (alive is not None and not alive()):
            return pred() or None
        time.sleep(0.02)


# feeder_now(log), feeder_wait(log, s, pid=None, budget): feeder_clock.py's
# (a module of its own, so lib.sh's waits start a Python without this
# file's imports)
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from feeder_clock import feeder_now, feeder_wait  # noqa: E402


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class HostSim:
    """host-sim on slcan-tcp (its --port-file), stdout and stderr kept."""

    def __init__(self, args=(), seconds=None, tmp=None):
        if not os.access(HOST_SIM, os.X_OK):
            raise Fail(f"{HOST_SIM} not built (make build/host/host-sim)")
        self.dir = tmp or tempfile.mkdtemp(prefix="host-sim.")
        self._own_dir = tmp is None
        self.port_file = os.path.join(self.dir, "host-sim.port")
        self.out = open(os.path.join(self.dir, "host-sim.out"), "w+")
        cmd = [HOST_SIM, "--can", "slcan-tcp:127.0.0.1:0", "--port-file", self.port_file]
        if seconds is not None:
            cmd += ["--seconds", str(seconds)]
        self.proc = subprocess.Popen(cmd + list(args), stdout=self.out, stderr=subprocess.STDOUT, text=True)
        if not wait_until(lambda: os.path.exists(self.port_file), alive=lambda: self.proc.poll() is None):
            out = self.output()
            self.stop()
            raise Fail(f"host-sim did not start: {out.strip()}")
        with open(self.port_file) as f:
            self.port = int(f.read())
        self.can = f"slcan-tcp:127.0.0.1:{self.port}"

    def output(self):
        self.out.flush()
        self.out.seek(0)
        return self.out.read()

    def stop(self, timeout=30):
        """SIGTERM, wait: (exit status, everything it printed)."""
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        out = self.output()
        self.out.close()
        if self._own_dir:
            shutil.rmtree(self.dir, ignore_errors=True)
        return self.proc.returncode, out

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if not self.out.closed:
            self.stop()


def connect_unix(path, timeout=10.0, budget=WAIT_S):
    """A connection to QEMU's unix socket once it listens: QEMU creates the
    file (bind) a moment before it listens, and a connect in between is
    refused (a loaded machine makes the moment long). A wait for the
    socket's state, with the budget of every wait here."""
    end = time.monotonic() + budget
    while True:
        s = socket.socket(socket.AF_UNIX)
        s.settimeout(timeout)
        try:
            s.connect(path)
            return s
        except (ConnectionRefusedError, FileNotFoundError):
            s.close()
            if time.monotonic() >= end:
                raise
            time.sleep(0.02)


def monitor_command(path, command, timeout=10.0):
    """One QEMU human-monitor command over its unix socket: the answer,
    without the echo, the prompts and the terminal escapes."""
    with connect_unix(path, timeout) as m:
        buf = b""
        while b"(qemu)" not in buf:  # the banner and the first prompt
            d = m.recv(4096)
            if not d:
                raise Fail(f"QEMU monitor {path}: closed")
            buf += d
        m.sendall(command.encode() + b"\n")
        buf = b""
        while b"(qemu)" not in buf:
            d = m.recv(4096)
            if not d:  # quit: the monitor goes away
                break
            buf += d
    text = re.sub(r"\x1b\[[0-9;]*[A-Za-z]", "", buf.decode(errors="replace")).replace("\r", "")
    text = text.split("(qemu)")[0]
    lines = text.split("\n")
    if lines and lines[0].endswith(command):  # the echo, drawn a character at a time
        lines = lines[1:]
    return "\n".join(lines).strip("\n")


def qemu_port(mon, chardev="serial0"):
    """The TCP port QEMU listens on for chardev (opened with port 0)."""
    text = monitor_command(mon, "info chardev")
    m = re.search(rf"^{re.escape(chardev)}: filename=\S*tcp:[^:,]+:(\d+)", text, re.M)
    if not m:
        raise Fail(f"no TCP port for {chardev} in 'info chardev': {text!r}")
    return int(m.group(1))


class QemuBoard:
    """The qemu-netduinoplus2 board under QEMU as `make qemu` boots it
    (boards/qemu-netduinoplus2/qemu.mk: the bootloader, the factory image in
    slot A at 0x08020000, -icount shift=3,sleep=off, the serial line without
    Nagle's delay), USART1 (the SLCAN adapter) on a TCP port the kernel
    picked: no race for a free port between tests running side by side."""

    def __init__(self, boot=None, factory=None, gdb=False, extra=(), tmp=None):
        boot = boot or os.path.join(QEMU_DIR, "boot.elf")
        factory = factory or os.path.join(QEMU_DIR, "feeder-factory.bin")
        for f in (boot, factory):
            if not os.path.exists(f):
                raise Fail(f"{f} not built (make firmware BOARD=qemu-netduinoplus2)")
        if shutil.which(QEMU) is None:
            raise Fail(f"{QEMU} missing: apt-get install qemu-system-arm")
        self.dir = tmp or tempfile.mkdtemp(prefix="qemu.")
        self._own_dir = tmp is None
        self.mon = os.path.join(self.dir, "monitor.sock")
        self.gdb_path = os.path.join(self.dir, "gdb.sock") if gdb else None
        self.log = open(os.path.join(self.dir, "qemu.log"), "w+")
        cmd = [QEMU, "-M", "netduinoplus2", "-nographic", "-kernel", boot,
               "-device", f"loader,file={factory},addr=0x08020000,force-raw=on",
               "-icount", "shift=3,sleep=off",
               "-serial", "tcp:127.0.0.1:0,server,nowait,nodelay",
               "-monitor", f"unix:{self.mon},server,nowait"]
        if gdb:
            cmd += ["-gdb", f"unix:{self.gdb_path},server,nowait"]
        self.proc = subprocess.Popen(cmd + list(extra), stdin=subprocess.DEVNULL, stdout=self.log,
                                     stderr=subprocess.STDOUT)
        self.started = time.monotonic()
        if not wait_until(lambda: os.path.exists(self.mon), alive=lambda: self.proc.poll() is None):
            out = self.output()
            self.stop()
            raise Fail(f"QEMU did not start: {out}")
        self.port = qemu_port(self.mon)
        self.can = f"slcan-tcp:127.0.0.1:{self.port}"

    def monitor(self, command):
        return monitor_command(self.mon, command)

    def output(self):
        self.log.flush()
        self.log.seek(0)
        return self.log.read()[-2000:]

    def stop(self):
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        if not self.log.closed:
            self.log.close()
        if self._own_dir:
            shutil.rmtree(self.dir, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


def main(argv):
    if argv[:1] == ["free-port"]:
        print(free_port())
    elif len(argv) == 2 and argv[0] == "qemu-port":
        print(qemu_port(argv[1]))
    elif len(argv) == 3 and argv[0] == "monitor":
        print(monitor_command(argv[1], argv[2]))
    else:
        print("usage: testlib.py free-port | qemu-port MONITOR | monitor MONITOR COMMAND", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except (Fail, OSError) as e:
        print(f"testlib.py: {e}", file=sys.stderr)
        sys.exit(1)
