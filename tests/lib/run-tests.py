#!/usr/bin/env python3
"""run-tests.py - make test's runner: runs the test programs and scripts it
is given, several at once, and prints what each took.

    tests/lib/run-tests.py [--jobs N] [--log-dir DIR] [--costs FILE]...
                           [--record FILE] [--timeout S] TEST...

Scheduling: each test has a cost, its wall time and CPU time (user + sys,
its children included) as measured before: the last run's (--record, read
back as the first --costs) or the tree's (tests/lib/test-costs.txt, as
measured on the reference machine); a test not in either (a new one) gets
half a core and starts before every known one, as it may be the longest
(its first run records its cost). Then the longest start first (the
critical path), and a test starts
while the cores it needs (CPU / wall: 0.2 for one that mostly waits in real
time, up to 2 for QEMU beside QEMU) fit in --jobs (default: the machine's
cores) beside those running. A test that does not fit keeps its place:
a later one starts before it only if it fits beside it or ends (by its
cost) before the cores it waits for are free (backfilling). A test never
waits for a free core when nothing else runs.

At the end: the cores the tests left idle (their CPU spread over their
wall), in all, in the first minute and after the last start (the tail).

Each test's stdout and stderr go to DIR/<test>.log (build/test-logs/),
whole; a line per test as it ends, the logs of the failed ones at the end,
then the times sorted (wall, CPU), the sums per group (the test's folder),
the machine's load while it ran, and "N passed, N failed" (and "failed:
..."): exit 1 if any failed. A test that runs longer than --timeout (default
3600 s, TEST_TIMEOUT) is killed with its process group and fails: a guard
against a hung test, far above what a loaded machine makes of any test
(900 s killed the analysis with a cold cache and the SLCAN VM test at a
load average of 27 on 2 cores).
"""
import argparse
import os
import signal
import sys
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
DEFAULT_COST = (10.0, 5.0)


def read_costs(paths):
    """{test: (wall s, cpu s)}; earlier files win."""
    costs = {}
    for path in reversed(paths):
        try:
            with open(path) as f:
                for line in f:
                    parts = line.split()
                    if len(parts) == 3 and not line.startswith("#"):
                        try:
                            costs[parts[2]] = (float(parts[0]), float(parts[1]))
                        except ValueError:
                            pass
        except OSError:
            pass
    return costs


def group_of(test):
    """tests/e2e/x.sh -> e2e; build/host/tests/firmware/test_x -> firmware;
    build/host/crypto/test_x -> crypto."""
    parts = test.split("/")
    if "tests" in parts[:-1]:
        i = len(parts) - 2 - parts[-2::-1].index("tests")
        return parts[i + 1] if i + 1 < len(parts) - 1 else parts[i]
    return parts[-2] if len(parts) > 1 else "."


def log_name(test):
    return test.replace("/", "_") + ".log"


def load_avg():
    try:
        with open("/proc/loadavg") as f:
            return float(f.read().split()[0])
    except OSError:
        return 0.0


def cores_hint(test):
    """A script's own statement of the cores it needs ("# run-tests: cores
    N" in its first 100 lines), or None. For a test that paces in real time
    on top of CPU-bound emulators (the SLCAN VM test: TCG, the board's QEMU
    and host-sim's real-time plant), the recorded cost understates the
    need: under contention its wall time stretches and CPU / wall falls,
    so the runner would pack more beside it, and host-sim would fall
    behind the wall clock the VM's budgets run on."""
    try:
        with open(os.path.join(ROOT, test), "r", errors="replace") as f:
            for _, line in zip(range(100), f):
                if line.startswith("# run-tests: cores "):
                    return float(line.split()[3])
    except (OSError, ValueError, IndexError):
        pass
    return None


class Job:
    def __init__(self, test, cost):
        self.test, self.cost = test, cost
        wall, cpu = cost
        self.need = min(2.0, max(0.2, cpu / wall if wall > 0 else 0.5))
        hint = cores_hint(test) if not test.startswith("build/") else None
        if hint is not None:
            self.need = min(2.0, max(self.need, hint))
        self.pid = None
        self.t0 = self.wall = self.cpu = 0.0
        self.status = None
        self.timed_out = False


# A test that runs make itself (the analysis, the update test's variants)
# gets a make of its own, not the jobserver of the make that ran this.
ENV = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL", "MAKEOVERRIDES")}


def start(job, log_dir):
    log = os.path.join(log_dir, log_name(job.test))
    fd = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    null = os.open(os.devnull, os.O_RDONLY)
    path = job.test if os.path.isabs(job.test) else os.path.join(ROOT, job.test)
    actions = [(os.POSIX_SPAWN_DUP2, null, 0), (os.POSIX_SPAWN_DUP2, fd, 1), (os.POSIX_SPAWN_DUP2, fd, 2)]
    job.t0 = time.monotonic()
    try:
        job.pid = os.posix_spawn(path, [path], ENV, file_actions=actions, setsid=True)
    except OSError as e:
        os.write(fd, ("run-tests: cannot run %s: %s\n" % (job.test, e)).encode())
        job.status, job.pid = 127, None
    finally:
        os.close(fd)
        os.close(null)


def free_at(running, room, now):
    """When (monotonic, by the recorded costs) the running tests' needs
    will have fallen to ROOM cores: the blocked test's reservation."""
    used = sum(j.need for j in running)
    for end, need in sorted((max(now, j.t0 + j.cost[0]), j.need) for j in running):
        if used <= room + 1e-9:
            return now
        used -= need
        now = end
    return now


def kill_group(pid, sig):
    try:
        os.killpg(pid, sig)
    except OSError:
        pass


def main():
    ap = argparse.ArgumentParser(description="make test's runner")
    ap.add_argument("--jobs", type=float, default=float(os.cpu_count() or 2))
    ap.add_argument("--log-dir", default=os.path.join(ROOT, "build", "test-logs"))
    ap.add_argument("--costs", action="append", default=[])
    ap.add_argument("--record")
    ap.add_argument("--timeout", type=float, default=float(os.environ.get("TEST_TIMEOUT", "3600")))
    ap.add_argument("tests", nargs="+")
    a = ap.parse_args()
    os.makedirs(a.log_dir, exist_ok=True)
    os.chdir(ROOT)
    costs = read_costs(([a.record] if a.record else []) + a.costs)
    seen, tests = set(), []
    for t in a.tests:
        if t not in seen:
            seen.add(t)
            tests.append(t)
    jobs = [Job(t, costs.get(t, DEFAULT_COST)) for t in tests]
    # unknown tests first (a new test's cost is a guess: starting it late
    # could put a long one at the end), then the known ones longest first
    pending = sorted(jobs, key=lambda j: (j.test in costs, -j.cost[0]))
    running, done = {}, []
    t_start = time.monotonic()
    loads, next_load = [], 0.0
    interrupted = False

    def on_signal(sig, frame):
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, on_signal)
    print("run-tests: %d tests, %.0f cores, longest first; logs in %s" %
          (len(jobs), a.jobs, os.path.relpath(a.log_dir, ROOT)), flush=True)
    try:
        while pending or running:
            # start what fits: in order, but a test that does not fit lets
            # the next (smaller) one try, if that one does not delay it: it
            # fits beside the first blocked test's reservation, or ends
            # (by its cost) before the running ones free the blocked one's
            # cores (backfilling). Without the reservation a test that
            # needs 1.5 cores waited behind ever new small ones to the end.
            used = sum(j.need for j in running.values())
            blocked, reserve_at = None, 0.0
            now = time.monotonic()
            for job in list(pending):
                if running and used + job.need > a.jobs + 1e-9:
                    if blocked is None:
                        blocked, reserve_at = job, free_at(running.values(), a.jobs - job.need, now)
                    continue
                if (blocked is not None and used + job.need > a.jobs - blocked.need + 1e-9
                        and now + job.cost[0] > reserve_at):
                    continue
                pending.remove(job)
                start(job, a.log_dir)
                if job.pid is None:
                    done.append(job)
                    report(job)
                    continue
                running[job.pid] = job
                used += job.need
            now = time.monotonic()
            if now >= next_load:
                loads.append(load_avg())
                next_load = now + 5
            if not running:
                continue
            # reap one (or time one out)
            pid, status, ru = os.wait4(-1, os.WNOHANG)
            if pid == 0:
                for job in running.values():
                    if not job.timed_out and now - job.t0 > a.timeout:
                        job.timed_out = True
                        kill_group(job.pid, signal.SIGKILL)
                time.sleep(0.05)
                continue
            job = running.pop(pid, None)
            if job is None:
                continue
            job.wall = time.monotonic() - job.t0
            job.cpu = ru.ru_utime + ru.ru_stime
            job.status = os.waitstatus_to_exitcode(status)
            kill_group(pid, signal.SIGKILL)  # anything it left behind
            done.append(job)
            report(job)
    except KeyboardInterrupt:
        interrupted = True
        for job in running.values():
            kill_group(job.pid, signal.SIGKILL)
        print("run-tests: interrupted", flush=True)
    total = time.monotonic() - t_start
    loads.append(load_avg())

    failed = [j for j in done if j.status != 0]
    for j in failed:
        print("\n==== %s (%s) ====" % (j.test, describe(j)))
        try:
            with open(os.path.join(a.log_dir, log_name(j.test)), errors="replace") as f:
                sys.stdout.write(f.read())
        except OSError:
            pass
    print("\n---- wall / CPU per test (s; CPU = user + sys, children included), longest first")
    for j in sorted(done, key=lambda j: -j.wall):
        print("%8.1f %8.1f  %s%s" % (j.wall, j.cpu, j.test, "" if j.status == 0 else "  FAILED"))
    groups = {}
    for j in done:
        g = groups.setdefault(group_of(j.test), [0, 0.0, 0.0])
        g[0] += 1
        g[1] += j.wall
        g[2] += j.cpu
    print("---- per group: tests, wall summed, CPU summed (s)")
    for name, (n, w, c) in sorted(groups.items(), key=lambda kv: -kv[1][2]):
        print("%-12s %3d %8.1f %8.1f" % (name, n, w, c))
    cpu = sum(j.cpu for j in done)
    print("---- %.1f s wall for the tests, %.1f s CPU (%.2f cores busy on average); load average %.2f .. %.2f "
          "(mean %.2f) while they ran" % (total, cpu, cpu / total if total > 0 else 0, min(loads), max(loads),
                                           sum(loads) / len(loads)))
    print(idle_report([j for j in done if j.wall > 0], t_start, total, a.jobs))
    if a.record and not interrupted:
        try:
            tmp = a.record + ".tmp"
            rec = read_costs([a.record])  # the tests this run did not run keep theirs
            for j in done:
                if j.status == 0:
                    rec[j.test] = (j.wall, j.cpu)
            with open(tmp, "w") as f:
                f.write("# wall_s cpu_s test (the last runs: tests/lib/run-tests.py --record)\n")
                for t in sorted(rec):
                    f.write("%.1f %.1f %s\n" % (rec[t][0], rec[t][1], t))
            os.replace(tmp, a.record)
        except OSError:
            pass
    passed = len(done) - len(failed)
    not_run = len(jobs) - len(done)
    print()
    print("%d passed, %d failed" % (passed, len(failed) + not_run))
    if failed or not_run:
        print("failed:" + "".join(" " + j.test for j in failed) + (" (%d not run)" % not_run if not_run else ""))
        return 1
    return 0


def idle_report(done, t_start, total, cores):
    """The cores the tests left idle: each test's CPU spread evenly over its
    wall, summed per interval, against --jobs. In all, in the first 60 s,
    and in the tail: from the last test's start (nothing left to start)
    to the end, where only the longest ones still run. An estimate (a test
    is not evenly busy), but it says whether the order wastes the end."""
    if not done or total <= 0:
        return "---- cores idle: no test ran"
    spans = [(j.t0 - t_start, j.t0 - t_start + j.wall, j.cpu / j.wall) for j in done]
    edges = sorted(set([0.0, total] + [t for a, b, _ in spans for t in (a, b) if 0.0 <= t <= total]))
    last_start = max(a for a, _, _ in spans)

    def idle_in(lo, hi):
        s = 0.0
        for x0, x1 in zip(edges, edges[1:]):
            a, b = max(x0, lo), min(x1, hi)
            if b <= a:
                continue
            busy = sum(r for s0, s1, r in spans if s0 <= a and s1 >= b)
            s += max(0.0, cores - busy) * (b - a)
        return s

    return ("---- cores idle (each test's CPU spread over its wall, against %.0f cores): %.0f core-s in all; "
            "%.0f in the first 60 s; %.0f in the last %.0f s (after the last test started)" %
            (cores, idle_in(0.0, total), idle_in(0.0, min(60.0, total)), idle_in(last_start, total),
             total - last_start))


def describe(j):
    if j.timed_out:
        return "killed after %.0f s" % j.wall
    if j.status is not None and j.status < 0:
        return "signal %d" % -j.status
    return "exit %s" % j.status


def report(j):
    print("%s %7.1f s %7.1f s CPU  %s%s" % ("PASS" if j.status == 0 else "FAIL", j.wall, j.cpu, j.test,
                                            "" if j.status == 0 else "  (%s)" % describe(j)), flush=True)


if __name__ == "__main__":
    sys.exit(main())
