"""tests/lib/feeder_clock.py - the feeder's clock in host-sim's --can-log
(testlib.py re-exports both; lib.sh's tl_feeder_now / tl_feeder_wait run
this file as a command, which imports nothing but os, sys and time: a
start costs ~0.02 CPU s, testlib.py's imports three times that, and the
e2e scripts wait a few hundred times).

  feeder_now(log)                 the feeder time (s) of the log's last line
  feeder_wait(log, s, pid=None)   until s more seconds of feeder time passed

As a command: feeder_clock.py now LOG | wait LOG SECONDS [PID] (exit 1 if
the budget, TL_WAIT_S, default 120 s, ran out or PID ended first).
"""
import os
import sys
import time

WAIT_S = float(os.environ.get("TL_WAIT_S", "120"))
# How close to the end of a wait it polls (every 20 ms): host-sim's feeder
# time runs at most as fast as the wall clock (it slips, never races), and
# the log's last line is at most a Status period (20 ms) behind it, so until
# then the wait sleeps. A loaded machine only makes feeder time slower.
POLL_S = 0.02
NEAR_S = 0.2


def feeder_now(log):
    """The feeder time (s) of the last complete line of host-sim's
    --can-log: a frame ("0.123456 n>h 033#...") or a state change
    ("# 0.123700 state idle"); 0 before the first."""
    try:
        with open(log, "rb") as f:
            f.seek(0, os.SEEK_END)
            size = f.tell()
            f.seek(max(0, size - 1024))
            tail = f.read()
    except OSError:
        return 0.0
    t = 0.0
    # the last three complete lines (after the last newline: one being written)
    for line in tail.split(b"\n")[-4:-1]:
        f = line.split()
        try:
            v = float(f[1] if f[:1] == [b"#"] else f[0])
        except (IndexError, ValueError):
            continue
        t = max(t, v)
    return t


def feeder_wait(log, seconds, pid=None, budget=WAIT_S):
    """Until seconds more of feeder time have passed in host-sim's --can-log
    (False if the budget ran out or the process pid ended first)."""
    end = feeder_now(log) + seconds
    deadline = time.monotonic() + budget

    def alive():
        if pid is None:
            return True
        try:
            os.kill(pid, 0)
            return True
        except OSError:
            return False

    while True:
        now = feeder_now(log)
        if now >= end:
            return True
        left = deadline - time.monotonic()
        if left <= 0 or not alive():
            return feeder_now(log) >= end
        time.sleep(min(max(end - now - NEAR_S, POLL_S), left))


def main(argv):
    if len(argv) == 2 and argv[0] == "now":
        print("%.6f" % feeder_now(argv[1]))
    elif len(argv) in (3, 4) and argv[0] == "wait":
        return 0 if feeder_wait(argv[1], float(argv[2]), int(argv[3]) if len(argv) == 4 else None) else 1
    else:
        print("usage: feeder_clock.py now LOG | wait LOG SECONDS [PID]", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
