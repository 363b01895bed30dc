#!/usr/bin/env python3
"""analyze.py - make analyze: runs the static analysers, compares their
findings with the baselines, prints a summary, fails on anything new.

Run through `make analyze` (tests/analysis/analysis.mk), which builds the
-fanalyzer / stack-usage objects first and passes the file lists and flags
in AN_* environment variables (from the fragments that build them).

  layers       tests/analysis/layers.py: the firmware's include and link
               graphs, their circles (Tarjan) and forbidden edges (the
               layer order, the tick's API, the bootloader's and the host
               tools' reach); never baselined
  cppcheck     firmware (host and 32-bit ARM platform), hal, boards, host-sim, model
  clang-tidy   the same files with the real builds' flags (.clang-tidy-like
               options below), clang's static analyzer on the code that
               ships and host-sim's HAL only (TIDY_ANALYZED)
  fanalyzer    the diagnostics of the -fanalyzer builds (host firmware, both
               ARM board images), read from each object's .log
  stack        tests/analysis/stack.py per board image and per bootloader
               (its own gate)
  eva          Frama-C EVA on the tick path (tests/analysis/eva/), every
               alarm listed in tests/analysis/eva-alarms.txt
  misra        cppcheck's MISRA addon on firmware/: counts, information only
  format       clang-format 14 --dry-run against .clang-format: every C file
               (.c, .h) of firmware/, hal/, boards/, host-sim/, model/ and
               tests/ formatted (clang-format -i FILE formats one); never
               baselined

Baseline (tests/analysis/baseline.txt), one accepted finding per line:
    tool | file | check id | text the message contains | reason
A finding matches when tool, file and id are equal and the message
contains the text (line numbers are not part of the key, so unrelated edits
do not break it). EVA's list: file | function | kind | property | reason
(property as EVA prints it, tmp_N written tmp_*).

Options: --only TOOL[,TOOL]  run some tools only;
         --shard K/N         clang-tidy on the K-th of N parts (1..N) of
                             the files, dealt out by expected cost: make
                             test runs the gates as several tests side by
                             side (run-analysis.sh);
         --suggest           print each new finding as a baseline line (its
                             reason to be written: REASON);
         --files F...        analyse these files (with the host firmware's
                             flags) instead of the tree: the gate's self-test.
"""
import csv
import hashlib
import os
import re
import shutil
import shlex
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor

HERE = os.path.dirname(os.path.abspath(__file__))
# threads per tool: make test runs the gates as separate tests, one core
# each, and its runner packs them (AN_JOBS=1: run-analysis.sh)
JOBS = max(1, int(os.environ.get("AN_JOBS", "2")))

TIDY_CHECKS = ",".join([
    "-*", "bugprone-*", "cert-*", "clang-analyzer-*", "readability-function-cognitive-complexity",
    # Noise for this code base, each disabled for a reason:
    # fixed-point helpers and HAL calls take several integers of one type by
    # design (value, shift; index, value): the names say which is which.
    "-bugprone-easily-swappable-parameters",
    # printf/fprintf results of the host tools' diagnostics: nothing to do
    # when stderr fails (the exit status says the rest).
    "-cert-err33-c",
    # Annex K (memcpy_s & co): not in glibc, not in a freestanding build.
    "-clang-analyzer-security.insecureAPI.DeprecatedOrUnsafeBufferHandling",
    # CERT's names for bugprone checks already on (clang-tidy registers the
    # same check, same options, under each: it ran three times, a third of
    # the host tools' clang-tidy time): each once, by its bugprone name.
    "-cert-dcl37-c", "-cert-dcl51-cpp",  # bugprone-reserved-identifier
    "-cert-exp42-c", "-cert-flp37-c",  # bugprone-suspicious-memory-comparison
])
TIDY_CONFIG = "{CheckOptions: [{key: readability-function-cognitive-complexity.Threshold, value: 25}]}"
CPPCHECK = ["cppcheck", "-q", "--std=c11", "--enable=warning,style,performance,portability",
            # -j2 whatever JOBS says: cppcheck does its whole-program
            # (ctu*) checks only with one job, and the baseline is for -j2
            # (with -j1 ctuuninitvar reads the fault record's .noinit
            # words, uninitialised by design, as a defect)
            "--inline-suppr", "--template={file}\t{line}\t{id}\t{message}", "-j2"]


def env_list(name):
    return os.environ.get(name, "").split()


class Finding:
    def __init__(self, tool, file, line, ident, msg):
        msg = msg.strip().replace("\u2018", "'").replace("\u2019", "'")
        self.tool, self.file, self.line, self.id, self.msg = tool, os.path.normpath(file), line, ident, msg

    def key(self):
        return (self.tool, self.file, self.line, self.id, self.msg)

    def __str__(self):
        return "%s: %s:%s: [%s] %s" % (self.tool, self.file, self.line, self.id, self.msg)


def run(cmd, **kw):
    return subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


# ---- a cache of tool runs: make test runs this every time, and unchanged
# inputs give the same findings. The key is the command and the contents of
# every C file it names with every header those include (found as the
# preprocessor would with the command's -I flags, so a header change reruns
# only the files that include it). build/analyze/cache/.
INCLUDE = re.compile(r'^[ \t]*#[ \t]*include[ \t]*([<"])([^">]+)[">]', re.M)
_includes_of = {}


def _includes(path):
    if path not in _includes_of:
        with open(path, errors="replace") as fh:
            _includes_of[path] = INCLUDE.findall(fh.read())
    return _includes_of[path]


def _deps(files, flags):
    """{file: [the project headers it includes, directly or not]}: each
    #include "x" looked up beside its includer, then in the -I directories,
    each #include <x> in the -I directories (a system header is not in the
    key, as gcc -MM leaves it out). Every #include counts whatever #if it
    is under: a key with a header too many only reruns a file needlessly.
    (gcc -MM cost 7 CPU s over the gate even with one run for all the
    files of a group, this a tenth of a second.)"""
    dirs = [a[2:] for a in flags if a.startswith("-I") and len(a) > 2]
    out = {}
    for f in files:
        seen, todo = set(), [f]
        while todo:
            p = todo.pop()
            for kind, name in _includes(p):
                for d in ([os.path.dirname(p)] if kind == '"' else []) + dirs:
                    q = os.path.normpath(os.path.join(d, name))
                    if os.path.isfile(q):
                        if q not in seen:
                            seen.add(q)
                            todo.append(q)
                        break
        out[f] = sorted(seen)
    return out


def _digest(parts, paths):
    h = hashlib.sha256("\0".join(parts).encode())
    for f in sorted(set(paths)):
        h.update(f.encode())
        with open(f, "rb") as fh:
            h.update(fh.read())
    return h.hexdigest()


def _inputs_digest(cmd):
    srcs = [a for a in cmd if a.endswith(".c") and os.path.isfile(a)]
    flags = [a for a in cmd if a.startswith(("-I", "-D"))]
    for a in cmd:
        if a.startswith("-cpp-extra-args="):
            flags += [f for f in a.split("=", 1)[1].split() if f.startswith(("-I", "-D"))]
    files = set(srcs)
    for deps in _deps(srcs, flags).values():
        files |= set(deps)
    return _digest(cmd, files)


def run_cached(cmd):
    d = os.path.join(os.environ.get("AN_DIR", "build/analyze"), "cache")
    os.makedirs(d, exist_ok=True)
    path = os.path.join(d, _inputs_digest(cmd))
    if os.path.exists(path):
        with open(path) as fh:
            rc, rest = fh.read().split("\n", 1)
        out, err = rest.split("\0", 1)
        return subprocess.CompletedProcess(cmd, int(rc), out, err)
    t0 = os.times()
    r = run(cmd)
    t1 = os.times()
    # each run's CPU seconds (the children's user + sys), for finding the
    # costly files and balancing the shards: build/analyze/costs.txt, one
    # line per run (with one thread only: children of two would mix)
    if JOBS == 1:
        with open(os.path.join(d, "..", "costs.txt"), "a") as fh:
            fh.write("%.2f %s %s\n" % (t1[2] + t1[3] - t0[2] - t0[3], cmd[0], next((a for a in cmd if a.endswith(".c")), "-")))
    if r.returncode in (0, 1):
        with open(path + ".tmp", "w") as fh:
            fh.write("%d\n%s\0%s" % (r.returncode, r.stdout, r.stderr))
        os.replace(path + ".tmp", path)
    return r


# ---- groups: files and the flags they are built with ----
def groups(only_files):
    gen = os.environ.get("AN_HOST_GEN", "build/host/gen")
    host = env_list("AN_HOST_FLAGS") or ["-std=c11", "-D_POSIX_C_SOURCE=200809L"]
    fw_flags = host + ["-ffreestanding", "-I.", "-I" + gen]
    if only_files:
        return [("host-firmware", only_files, fw_flags, "host")]
    arm = env_list("AN_ARM_FLAGS")
    return [
        ("host-firmware", env_list("AN_FW_SRC"), fw_flags, "host"),
        ("host-sim+model", env_list("AN_HOSTSIM_SRC") + env_list("AN_MODEL_SRC"),
         host + ["-I.", "-I" + gen, "-I" + os.environ.get("AN_HOST_KEY", "build/host/key")], "host"),
        ("host-sim/can", env_list("AN_CAN_SRC"), env_list("AN_CAN_FLAGS") + ["-I."], "host"),
        ("stm32f405-feeder", env_list("AN_F405_BOARD_SRC") + env_list("AN_FW_MAIN"),
         arm + env_list("AN_F405_INC"), "arm"),
        ("qemu-netduinoplus2", env_list("AN_QNP2_BOARD_SRC"), arm + env_list("AN_QNP2_INC"), "arm"),
    ]


ARM_CLANG = ["--target=arm-none-eabi", "-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=soft"]


def cppcheck(grps):
    out, nfiles = [], 0
    arm_seen = set()  # a file both STM32F4 boards build once, as clang-tidy's
    for name, files, flags, kind in grps:
        if kind == "arm":
            files = [f for f in files if f not in arm_seen]
            arm_seen.update(files)
        if not files:
            continue
        nfiles += len(files)
        opts = [f for f in flags if f.startswith(("-I", "-D"))]
        plat = ["--platform=unix32", "-D__arm__"] if kind == "arm" else ["--platform=unix64"]
        r = run_cached(CPPCHECK + plat + opts + files)
        for line in r.stderr.splitlines():
            p = line.split("\t")
            if len(p) == 4:
                out.append(Finding("cppcheck", p[0], p[1], p[2], p[3]))
            elif line.strip():
                out.append(Finding("cppcheck", "?", 0, "tool-output", line))
    return out, nfiles


TIDY_LINE = re.compile(r"^(/?[^:\s]+):(\d+):\d+: (warning|error): (.*) \[([^\]]+)\]$")

# What clang-tidy runs where (docs/testing.md, "What is analysed by what"):
# clang's static analyzer (clang-analyzer-*, 95 % of clang-tidy's time) on
# the code that ships or runs it: firmware/, boards/ and host-sim's HAL,
# which runs the firmware in host-sim and the tests. The host tools (the
# twin, feederctl, the plant, the CAN transports, the model) get the other
# checks (bugprone-*, cert-*, the cognitive complexity): there the analyzer
# found nothing the other checks did not (cert-flp30-c names the float loop
# counters its FloatLoopCounter did) at 70 % of clang-tidy's cost.
TIDY_ANALYZED = ("firmware/", "boards/", "host-sim/hal/")


def tidy_deep(path, only_files):
    return bool(only_files) or os.path.normpath(path).startswith(TIDY_ANALYZED)


def tidy_batch(checks, files, flags):
    """clang-tidy on the files, each file's findings cached apart: {file:
    [finding lines]}. Without the static analyzer several files in one
    process (its start-up and the libraries' page faults cost more than a
    small file's checks)."""
    d = os.path.join(os.environ.get("AN_DIR", "build/analyze"), "cache")
    os.makedirs(d, exist_ok=True)
    deps = _deps(files, flags)
    keys = {f: os.path.join(d, "tidy-" + _digest(["clang-tidy", checks, TIDY_CONFIG, f] + flags, [f] + deps[f]))
            for f in files}
    out, todo = {}, []
    for f in files:
        if os.path.exists(keys[f]):
            with open(keys[f]) as fh:
                out[f] = fh.read().splitlines()
        else:
            todo.append(f)
    # the files not cached: with the static analyzer one process each (it
    # keeps state from one file to the next: some checkers' function
    # descriptions, static, hold the first file's identifiers, so in one
    # process with several files valist.Uninitialized reported every
    # va_start'ed va_list of the later files, and a checker matching a
    # library call by name could miss it silently); without it JOBS
    # processes at most, each on a part of the files
    if ",-clang-analyzer-*" in checks:
        parts = [todo[i::JOBS] for i in range(min(JOBS, len(todo)))]
    else:
        parts = [[f] for f in todo]

    def one(part):
        t0 = os.times()
        r = run(["clang-tidy", "-quiet", "--checks=" + checks, "--config=" + TIDY_CONFIG] + part + ["--"] + flags)
        t1 = os.times()
        if JOBS == 1:  # each run's CPU (children's user + sys): build/analyze/costs.txt
            with open(os.path.join(d, "..", "costs.txt"), "a") as fh:
                fh.write("%.2f clang-tidy %d files from %s\n" % (t1[2] + t1[3] - t0[2] - t0[3], len(part), part[0]))
        got = {os.path.normpath(f): [] for f in part}
        for line in r.stdout.splitlines():
            m = TIDY_LINE.match(line)
            if m:
                g = os.path.normpath(os.path.relpath(m.group(1)))
                # (a line in a file not on the command line, say a .c
                # another includes: with the first file's, still reported)
                got[g if g in got else os.path.normpath(part[0])].append(line)
        res = {f: got[os.path.normpath(f)] for f in part}
        if r.returncode in (0, 1):
            for f in part:
                with open(keys[f] + ".tmp", "w") as fh:
                    fh.write("".join(l + "\n" for l in res[f]))
                os.replace(keys[f] + ".tmp", keys[f])
        if r.returncode not in (0, 1):  # (not cached above)
            res[part[0]] = res[part[0]] + ["%s:0:0: error: clang-tidy failed (%d): %s [tool-output]"
                                           % (part[0], r.returncode,
                                              (r.stderr.strip() or "no output")[-200:].replace("\n", " "))]
        return res

    with ThreadPoolExecutor(max(1, min(JOBS, len(parts)))) as ex:
        for res in ex.map(one, parts):
            out.update(res)
    return out


def clang_tidy(grps, shard=(1, 1), only_files=()):
    jobs = []
    # a file both STM32F4 boards build (the family's, the bootloader's
    # portable part) once: their flags differ only in the board's generated
    # headers, which are the same (one codegen rule, one signing key)
    arm_seen = set()
    for name, files, flags, kind in grps:
        extra = ARM_CLANG if kind == "arm" else []
        for f in files:
            if kind == "arm":
                if f in arm_seen:
                    continue
                arm_seen.add(f)
            deep = tidy_deep(f, only_files)
            checks = TIDY_CHECKS if deep else TIDY_CHECKS + ",-clang-analyzer-*"
            # the analyzer's cost grows with the file, the other checks'
            # hardly (a shard's weight)
            jobs.append((os.path.getsize(f) * (20 if deep else 1), f, checks, tuple(flags + extra)))
    # a shard: the files by weight, heaviest first, each to the lightest
    # shard so far, so the shards cost alike
    k, n = shard
    load = [0] * n
    mine = []
    for w, f, checks, flags in sorted(jobs, key=lambda j: (-j[0], j[1])):
        i = load.index(min(load))
        load[i] += w
        if i == k - 1:
            mine.append((f, checks, flags))
    batches = {}
    for f, checks, flags in mine:
        batches.setdefault((checks, flags), []).append(f)
    out = []
    for (checks, flags), files in sorted(batches.items()):
        for f, lines in tidy_batch(checks, files, list(flags)).items():
            for line in lines:
                m = TIDY_LINE.match(line)
                out.append(Finding("clang-tidy", os.path.relpath(m.group(1)), m.group(2), m.group(5), m.group(4)))
    return out, len(mine)


GCC_LINE = re.compile(r"^([^:\s]+):(\d+):\d+: (warning|error): (.*?)(?: \[(-W[^\]]+)\])?$")


def fanalyzer(objs):
    out = []
    for o in objs:
        try:
            with open(o + ".log") as f:
                text = f.read()
        except FileNotFoundError:
            out.append(Finding("fanalyzer", o, 0, "missing-log", "object not built by make analyze"))
            continue
        for line in text.splitlines():
            m = GCC_LINE.match(line)
            if m:
                out.append(Finding("fanalyzer", m.group(1), m.group(2), m.group(5) or m.group(3), m.group(4)))
    return out


def fanalyzer_files(files, flags):
    """The self-test: compile the given files with -fanalyzer (host)."""
    out = []
    for f in files:
        r = run(["gcc", "-fanalyzer", "-O2", "-Wall", "-Wextra", "-c", f, "-o", os.devnull] + flags)
        for line in r.stderr.splitlines():
            m = GCC_LINE.match(line)
            if m:
                out.append(Finding("fanalyzer", m.group(1), m.group(2), m.group(5) or m.group(3), m.group(4)))
    return out


# ---- the formatting: every C file of the product as .clang-format says ----
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
FORMAT_DIRS = ["firmware", "hal", "boards", "host-sim", "model", "tests"]
FORMAT_LINE = re.compile(r"^(/?[^:\s]+):(\d+):\d+: (?:warning|error): code should be clang-formatted")


def product_c_files():
    out = []
    for d in FORMAT_DIRS:
        for dirpath, dirnames, filenames in os.walk(os.path.join(ROOT, d)):
            dirnames.sort()
            out += [os.path.relpath(os.path.join(dirpath, f), ROOT) for f in sorted(filenames)
                    if f.endswith((".c", ".h"))]
    return out


def clang_format(files):
    """One finding per file clang-format would change (its first line), with
    the style given explicitly: a file outside the tree is checked against
    the tree's .clang-format, never against clang-format's default."""
    style = "--style=file:" + os.path.join(ROOT, ".clang-format")
    out = []
    for i in range(0, len(files), 50):
        r = run(["clang-format", style, "--dry-run", "-Werror"] + files[i:i + 50], cwd=ROOT)
        first = {}
        for line in r.stderr.splitlines():
            m = FORMAT_LINE.match(line)
            if m:
                first.setdefault(m.group(1), m.group(2))
        for f, ln in first.items():
            out.append(Finding("format", os.path.relpath(os.path.join(ROOT, f), ROOT), ln, "clang-format",
                               "not formatted as .clang-format says (clang-format -i %s)" % f))
        if r.returncode != 0 and not first:
            out.append(Finding("format", "?", 0, "clang-format", (r.stderr.strip() or "clang-format failed")[:200]))
    return out


# ---- Frama-C EVA ----
EVA_SRC = ["firmware/tick/tick.c", "firmware/tick/guard.c", "firmware/tick/drive.c", "firmware/tick/observer.c",
           "firmware/tick/transport.c", "firmware/tick/coeffs.c", "firmware/app/supervisor.c", "firmware/app/limits.c",
           "firmware/app/drive_limits.c", "firmware/store/config.c", "firmware/app.c", "firmware/app/sensor_check.c",
           "firmware/app/sweep.c", "firmware/app/resonance.c", "firmware/app/approach.c", "firmware/app/regulator.c", "firmware/proto/link.c",
           "firmware/proto/protocol.c", "firmware/proto/command_codec.c", "firmware/proto/report_codec.c",
           "firmware/proto/recipe_codec.c", "firmware/store/config_store.c", "firmware/base/fixed.c", "firmware/app/gate.c",
           "firmware/app/feed_rate.c"]


def eva():
    gen = os.environ.get("AN_HOST_GEN", "build/host/gen")
    adir = os.environ.get("AN_DIR", "build/analyze")
    os.makedirs(adir, exist_ok=True)
    report = os.path.join(adir, "eva-alarms.csv")
    inc = ["-I.", "-I" + gen, "-I" + os.path.join(HERE, "eva")]
    cmd = (["frama-c", "-c11", "-machdep", "x86_32", "-cpp-extra-args=" + " ".join(inc),
            os.path.join(HERE, "eva", "harness.c"), os.path.join(HERE, "eva", "hal_stub.c")] + EVA_SRC
           # -warn-signed-downcast: a value that leaves its fixed-point format
           # on a cast to a narrower signed type (the reciprocal's and the
           # transport's defects were of that kind). -eva-precision 1: the
           # state invariants are ACSL preconditions (eva-alarms.txt's
           # header) rather than what precision would have to infer; 3 took
           # about 3 minutes here (2 shared cores), 1 takes 20 to 50 s
           + ["-warn-signed-downcast", "-eva", "-eva-precision", "1", "-eva-msg-key=-summary", "-then", "-report-csv", report,
              "-report-no-proven"])
    # cached like the other tools (run_cached's key)
    cached = os.path.join(adir, "cache", "eva-" + _inputs_digest(cmd))
    if not (os.path.exists(cached) and os.path.exists(cached + ".log")):
        r = run(cmd)
        with open(os.path.join(adir, "eva.log"), "w") as f:
            f.write(r.stdout + r.stderr)
        if r.returncode != 0:
            return [Finding("eva", "?", 0, "frama-c", "frama-c failed (see %s/eva.log)" % adir)]
        os.makedirs(os.path.dirname(cached), exist_ok=True)
        with open(cached + ".log", "w") as g:
            g.write(r.stdout + r.stderr)
        with open(report) as f, open(cached + ".tmp", "w") as g:
            g.write(f.read())
        os.replace(cached + ".tmp", cached)
    out = []
    # a function on the path without code is taken at a guessed
    # specification: that must be a stub of eva/hal_stub.c instead
    with open(cached + ".log") as f:
        for m in re.finditer(r"(?:using specification for function|Neither code nor specification for function) (\w+)",
                             f.read()):
            if not m.group(1).startswith("Frama_C_"):
                out.append(Finding("eva", "tests/analysis/eva/hal_stub.c", 0, "missing-stub/" + m.group(1),
                                   "no code for %s on the tick path: add a stub" % m.group(1)))
    with open(cached) as f:
        for row in csv.DictReader(f, delimiter="\t"):
            if row["status"] in ("Valid", "Valid under hyp.", "Considered valid"):
                continue
            prop = re.sub(r"\btmp_\d+\b", "tmp_*", " ".join(row["property"].split()))
            out.append(Finding("eva", os.path.join(row["directory"], row["file"]), row["line"],
                               row["property kind"] + "/" + row["function"], prop))
    return out


# ---- baselines ----
def read_table(path, ncols):
    rows = []
    with open(path) as f:
        for n, line in enumerate(f, 1):
            line = line.strip()
            if not line or line.startswith("#"):
                continue
            p = [c.strip() for c in line.split(" | ")]
            if len(p) != ncols or not p[-1]:
                sys.exit("%s:%d: want %d fields separated by ' | ', the last a reason" % (path, n, ncols))
            rows.append((n, p))
    return rows


def match(findings, base, keyfn):
    used, new, ok = set(), [], []
    for fd in findings:
        hit = None
        for n, row in base:
            if keyfn(fd, row):
                hit = n
                break
        if hit is None:
            new.append(fd)
        else:
            used.add(hit)
            ok.append(fd)
    stale = [(n, row) for n, row in base if n not in used]
    return ok, new, stale


def base_key(fd, row):
    return row[0] == fd.tool and row[1] == fd.file and row[2] == fd.id and row[3] in fd.msg


def eva_key(fd, row):
    if "/" not in fd.id:  # a failure of the run itself (frama-c): never baselined
        return False
    kind, func = fd.id.split("/", 1)
    return row[0] == fd.file and row[1] == func and row[2] == kind and row[3] == fd.msg


def dedupe(fs):
    seen, out = set(), []
    for f in fs:
        if f.key() not in seen:
            seen.add(f.key())
            out.append(f)
    return out


def main(argv):
    only, files, suggest, shard = None, [], False, (1, 1)
    args = argv[1:]
    while args:
        a = args.pop(0)
        if a == "--only":
            only = set(args.pop(0).split(","))
        elif a == "--shard":
            m = re.fullmatch(r"(\d+)/(\d+)", args.pop(0) if args else "")
            if not m or not 1 <= int(m.group(1)) <= int(m.group(2)):
                sys.exit("analyze.py: --shard K/N with 1 <= K <= N")
            shard = (int(m.group(1)), int(m.group(2)))
        elif a == "--suggest":
            suggest = True
        elif a == "--files":
            files, args = args, []
        else:
            sys.exit("analyze.py: unknown argument %s" % a)
    want = lambda t: only is None or t in only
    # the tools, with the Debian packages that have them
    need = {"cppcheck": "cppcheck", "clang-tidy": "clang-tidy", "clang": "clang", "gcc": "gcc",
            "frama-c": "frama-c-base", "clang-format": "clang-format"}
    missing = ["%s (Debian package %s)" % (t, pkg) for t, pkg in need.items() if shutil.which(t) is None]
    if missing:
        sys.exit("analyze: not installed: " + ", ".join(missing))
    grps = groups(files)
    base = read_table(os.path.join(HERE, "baseline.txt"), 5)
    summary, failed = [], False

    def gate(tool, findings, nfiles, secs):
        nonlocal failed
        findings = dedupe(findings)
        ok, new, stale = match(findings, [b for b in base if b[1][0] == tool], base_key)
        for fd in new:
            print("NEW " + str(fd))
            if suggest:
                print("  baseline.txt: %s | %s | %s | %s | REASON" % (fd.tool, fd.file, fd.id, fd.msg))
        if not files and (tool != "clang-tidy" or shard == (1, 1)):  # a shard sees part of the findings
            for n, row in stale:
                print("note: baseline.txt:%d (%s) matches no finding any more: remove it" % (n, " | ".join(row[:3])))
        summary.append((tool, nfiles, len(findings), len(ok), len(new), secs))
        failed |= bool(new)

    if want("layers") and not files:
        t = time.time()
        r = run([sys.executable, os.path.join(HERE, "layers.py")], cwd=ROOT)
        print(r.stdout + r.stderr, end="")
        nf = len(re.findall(r"^(CIRCLE|FORBIDDEN)", r.stdout, re.M)) + (r.returncode != 0 and "layers: FAILED" not in r.stdout)
        failed |= r.returncode != 0
        summary.append(("layers", len(env_list("AN_LINK_OBJS")), nf, 0, nf, time.time() - t))
    if want("cppcheck"):
        t = time.time()
        fs, n = cppcheck(grps)
        gate("cppcheck", fs, n, time.time() - t)
    if want("clang-tidy"):
        t = time.time()
        fs, n = clang_tidy(grps, shard, files)
        gate("clang-tidy", fs, n, time.time() - t)
    if want("fanalyzer"):
        t = time.time()
        if files:
            fs, n = fanalyzer_files(files, grps[0][2]), len(files)
        else:
            objs = env_list("AN_F405_OBJS") + env_list("AN_QNP2_OBJS")
            fs, n = fanalyzer(objs), len(objs)
        gate("fanalyzer", fs, n, time.time() - t)
    if want("stack") and not files:
        t = time.time()
        nf = 0
        for board, ld, objs in (("stm32f405-feeder", os.environ.get("AN_F405_LD"), env_list("AN_F405_OBJS")),
                                ("qemu-netduinoplus2", os.environ.get("AN_QNP2_LD"), env_list("AN_QNP2_OBJS")),
                                ("stm32f405-feeder-boot", os.environ.get("AN_F405_BOOT_LD"),
                                 env_list("AN_F405_BOOT_OBJS")),
                                ("qemu-netduinoplus2-boot", os.environ.get("AN_QNP2_BOOT_LD"),
                                 env_list("AN_QNP2_BOOT_OBJS"))):
            r = run([sys.executable, os.path.join(HERE, "stack.py"), board, ld] + objs)
            print(r.stdout + r.stderr, end="")
            nf += len(re.findall(r"FINDING", r.stdout)) + (r.returncode != 0 and "FINDING" not in r.stdout)
            failed |= r.returncode != 0
        summary.append(("stack", 4, nf, 0, nf, time.time() - t))
    if want("eva") and not files:
        t = time.time()
        fs = dedupe(eva())
        ebase = read_table(os.path.join(HERE, "eva-alarms.txt"), 5)
        ok, new, stale = match(fs, ebase, eva_key)
        for fd in new:
            print("NEW " + str(fd))
            if suggest:
                kind, func = fd.id.split("/", 1)
                print("  eva-alarms.txt: %s | %s | %s | %s | REASON" % (fd.file, func, kind, fd.msg))
        for n, row in stale:
            print("note: eva-alarms.txt:%d (%s) is no alarm any more: remove it" % (n, " | ".join(row[:4])))
        summary.append(("eva", len(EVA_SRC) + 2, len(fs), len(ok), len(new), time.time() - t))
        failed |= bool(new)

    if want("format"):
        t = time.time()
        ffiles = [os.path.relpath(os.path.abspath(f), ROOT) for f in files] if files else product_c_files()
        gate("format", clang_format(ffiles), len(ffiles), time.time() - t)

    misra = None
    if want("misra") and not files:
        # information only, not a gate: cppcheck's MISRA C:2012 addon on the
        # portable firmware (rules without their texts: the addon is run
        # without the licensed rule file)
        t = time.time()
        fw = env_list("AN_FW_SRC")
        r = run_cached(["cppcheck", "-q", "--std=c11", "--addon=misra", "--template={file}\t{line}\t{id}\t{message}",
                        "-I.", "-I" + os.environ.get("AN_HOST_GEN", "build/host/gen")] + fw)
        rules = {}
        for line in r.stderr.splitlines():
            p = line.split("\t")
            if len(p) == 4 and p[2].startswith("misra"):
                rules[p[2]] = rules.get(p[2], 0) + 1
        top = sorted(rules.items(), key=lambda kv: -kv[1])[:6]
        print("misra (information, not gated): %d violations of %d rules in firmware/; most: %s"
              % (sum(rules.values()), len(rules), ", ".join("%s %d" % (k[12:], v) for k, v in top)))
        misra = (len(fw), sum(rules.values()), time.time() - t)
    print("%-11s %6s %9s %10s %5s %7s" % ("tool", "files", "findings", "baselined", "new", "time"))
    for tool, nfiles, nf, nb, nn, secs in summary:
        print("%-11s %6d %9d %10d %5d %6.1fs" % (tool, nfiles, nf, nb, nn, secs))
    if misra:
        print("%-11s %6d %9d %10s %5s %6.1fs" % ("misra-info", misra[0], misra[1], "-", "-", misra[2]))
    print("analyze: %s" % ("FAILED (new findings above)" if failed else "ok (no new findings)"))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
