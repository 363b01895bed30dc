#!/usr/bin/env python3
"""layers.py - make analyze's dependency check: the firmware's layers, the
circles and the forbidden edges, from the code itself.

  layers.py [--root DIR] [--objects OBJ...]

Two graphs over the firmware's modules (a module: a .c and its .h, or a
header alone; the path without its extension):
  include  every #include "..." of firmware/ and hal/ (root-relative);
  link     the symbols of the host objects (nm: who defines, who
           references; --objects, default $AN_LINK_OBJS).
Tarjan's algorithm finds their strongly connected components: any with
more than one module is a circle. An edge is forbidden when it breaks
  - the layer order: a module uses only layers of a lower rank (below) and
    its own group; in firmware/app/ only the modules before it in
    APP_ORDER;
  - the tick's API: nothing outside firmware/tick/ includes a tick/ header
    but tick.h (firmware/, boards/ and the host tools);
  - the bootloader's and the host tools' reach: they include of firmware/
    only base/, proto/, boot/common/ and the store's format headers (and
    hal/'s contracts; the bootloader also boot/core/).
The tests, the model and host-sim's simulated board (host-sim/hal, plant,
can, main.c) are white boxes or products of their own: not checked.

Prints the layers, the circles and the forbidden edges; exit 1 on any.
"""
import os
import re
import subprocess
import sys

# (name, rank, path prefixes): a module may use a lower rank or its own
# group; two groups of one rank may not use each other.
LAYERS = [
    ("base", 0, ["firmware/base/"]),
    ("hal", 1, ["hal/"]),
    ("tick", 2, ["firmware/tick/"]),
    ("proto", 3, ["firmware/proto/"]),
    ("boot/common", 3, ["firmware/boot/common/"]),
    ("store", 4, ["firmware/store/"]),
    ("app", 5, ["firmware/app/"]),
    ("boot/core", 5, ["firmware/boot/core/"]),
    ("root", 6, ["firmware/app", "firmware/main"]),  # after app: firmware/app/ is app's
]
# firmware/app/: each module uses only the ones before it.
APP_ORDER = ["io", "gate", "serial_addr", "limits", "drive_limits", "supervisor", "sensor_check", "resonance", "approach", "regulator",
             "track_control", "feed_rate", "sweep",
             "coeff_set", "update", "health", "reports", "recipes", "protocol"]
# What the bootloader and the host tools may include of firmware/.
STORE_FORMAT = ["firmware/store/config_params.h", "firmware/store/config_store.h", "firmware/store/coeff_blob.h"]
REACH = {
    "bootloader": (["firmware/boot/core/", "boards/*/boot/"],
                   ["firmware/base/", "firmware/proto/", "firmware/boot/common/", "firmware/boot/core/", "hal/"]
                   + STORE_FORMAT),
    # hal/: the contracts' types and the numbers they put on the wire (the
    # frame, the reset causes, the CAN and slot states); a host tool links
    # no HAL (its link line: host-sim.mk)
    "host tool": (["host-sim/feederctl/", "host-sim/mkimage/"],
                  ["firmware/base/", "firmware/proto/", "firmware/boot/common/", "hal/"] + STORE_FORMAT),
}
TICK_API = "firmware/tick/tick.h"
# where the tick-API rule applies (besides firmware/ itself)
TICK_RULE_DIRS = ["firmware", "boards", "host-sim/feederctl", "host-sim/mkimage"]
SCAN_DIRS = ["firmware", "hal", "boards", "host-sim/feederctl", "host-sim/mkimage"]
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def layer_of(path):
    for name, rank, prefixes in LAYERS:
        if any(path.startswith(p) for p in prefixes):
            return name, rank
    return None, None


def module_of(path):
    base, ext = os.path.splitext(path)
    return base if ext in (".c", ".h") else path


def app_index(mod):
    name = mod[len("firmware/app/"):]
    return APP_ORDER.index(name) if name in APP_ORDER else None


def matches(path, prefix):
    if "*" in prefix:
        return re.match(prefix.replace("*", "[^/]+"), path) is not None
    return path.startswith(prefix)


def scan(root):
    """{file: [included file]} for the C sources under SCAN_DIRS."""
    inc = {}
    for d in SCAN_DIRS:
        for dirpath, dirnames, filenames in os.walk(os.path.join(root, d)):
            dirnames.sort()
            for f in sorted(filenames):
                if f.endswith((".c", ".h", ".def")):
                    p = os.path.relpath(os.path.join(dirpath, f), root)
                    with open(os.path.join(root, p), errors="replace") as fh:
                        inc[p] = INCLUDE.findall(fh.read())
    return inc


def nm(objs):
    """{object: (defined symbols, referenced symbols)} (global ones), from
    one nm for all the objects (a process each cost 3 CPU s)."""
    out = {o: (set(), set()) for o in objs}
    if not objs:
        return out
    r = subprocess.run(["nm", "-P", "-A"] + list(objs), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        sys.exit("layers: nm: %s" % r.stderr.strip())
    for line in r.stdout.splitlines():
        o, _, rest = line.partition(": ")
        p = rest.split()
        if o not in out or len(p) < 2:
            continue
        defs, refs = out[o]
        if p[1] == "U":
            refs.add(p[0])
        elif p[1] in "TDBRCGSV":
            defs.add(p[0])
    return out


def source_of(obj):
    """build/host/obj/firmware/app/sweep.o -> firmware/app/sweep.c"""
    p = obj.replace(os.sep, "/")
    i = p.find("/obj/")
    return (p[i + 5:] if i >= 0 else p)[:-2] + ".c"


def tarjan(nodes, edges):
    index, low, on, stack, sccs = {}, {}, set(), [], []
    counter = [0]

    def strong(v):
        # iterative, so a deep graph can not overflow Python's stack
        work = [(v, iter(sorted(edges.get(v, ()))))]
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        while work:
            node, it = work[-1]
            nxt = next(it, None)
            if nxt is not None:
                if nxt not in index:
                    index[nxt] = low[nxt] = counter[0]
                    counter[0] += 1
                    stack.append(nxt)
                    on.add(nxt)
                    work.append((nxt, iter(sorted(edges.get(nxt, ())))))
                elif nxt in on:
                    low[node] = min(low[node], index[nxt])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                comp = []
                while True:
                    w = stack.pop()
                    on.discard(w)
                    comp.append(w)
                    if w == node:
                        break
                sccs.append(sorted(comp))

    for v in sorted(nodes):
        if v not in index:
            strong(v)
    return sccs


def edge_problem(a, b):
    """Why module a may not use module b (None if it may)."""
    la, ra = layer_of(a)
    lb, rb = layer_of(b)
    if la is None or lb is None or a == b:
        return None
    if la == lb:
        if la == "app":
            ia, ib = app_index(a), app_index(b)
            if ia is None or ib is None:
                return "%s not in APP_ORDER" % (a if ia is None else b)
            if ib > ia:
                return "app order: %s comes after %s" % (b[len("firmware/app/"):], a[len("firmware/app/"):])
        return None
    if rb < ra:
        return None
    return "layer order: %s (%s) uses %s (%s)" % (la, ra, lb, rb) if rb > ra else \
        "siblings: %s and %s (both rank %d)" % (la, lb, ra)


def main(argv):
    root = "."
    objs = os.environ.get("AN_LINK_OBJS", "").split()
    args = argv[1:]
    while args:
        a = args.pop(0)
        if a == "--root":
            root = args.pop(0)
        elif a == "--objects":
            objs, args = args, []
        else:
            sys.exit("layers.py: unknown argument %s" % a)
    inc = scan(root)
    fw_files = [f for f in inc if layer_of(f)[0]]
    nodes = {module_of(f) for f in fw_files}
    inc_edges, link_edges, findings = {}, {}, []

    def forbid(kind, a, b, why, via):
        findings.append("FORBIDDEN %s edge %s -> %s: %s (%s)" % (kind, a, b, why, via))

    for f in sorted(inc):
        for t in inc[f]:
            if f.startswith("firmware/") or f.startswith("hal/"):
                if layer_of(t)[0]:
                    a, b = module_of(f), module_of(t)
                    if a != b:
                        inc_edges.setdefault(a, set()).add(b)
                        why = edge_problem(a, b)
                        if why:
                            forbid("include", a, b, why, "%s includes %s" % (f, t))
            if t.startswith("firmware/tick/") and t != TICK_API and not f.startswith("firmware/tick/") \
                    and any(f.startswith(d + "/") for d in TICK_RULE_DIRS):
                forbid("include", module_of(f), module_of(t), "outside tick/ only tick.h",
                       "%s includes %s" % (f, t))
            for who, (dirs, allowed) in REACH.items():
                if any(matches(f, d) for d in dirs) and t.startswith(("firmware/", "hal/")) \
                        and not any(t == p or (p.endswith("/") and t.startswith(p)) for p in allowed):
                    forbid("include", module_of(f), module_of(t), "the %s's reach" % who,
                           "%s includes %s" % (f, t))
    syms = nm(objs)
    definer = {}
    for o, (defs, _) in syms.items():
        for s in defs:
            definer.setdefault(s, module_of(source_of(o)))
    external = set()
    for o, (_, refs) in sorted(syms.items()):
        a = module_of(source_of(o))
        nodes.add(a)
        for s in sorted(refs):
            b = definer.get(s)
            if b is None:
                external.add(s)
                continue
            if b == a:
                continue
            first = b not in link_edges.get(a, set())
            link_edges.setdefault(a, set()).add(b)
            why = edge_problem(a, b)
            if why and first:
                forbid("link", a, b, why, "%s references %s" % (a, s))
    edges = {}
    for g in (inc_edges, link_edges):
        for a, bs in g.items():
            edges.setdefault(a, set()).update(b for b in bs if b in nodes or layer_of(b)[0])
            nodes |= bs
    circles = [c for c in tarjan(nodes, edges) if len(c) > 1]

    print("layers (a module uses only lower ranks and its own group; firmware/app/ only the modules before it):")
    for name, rank, prefixes in LAYERS:
        mods = sorted({m for m in nodes if layer_of(m)[0] == name})
        if name == "app":
            listed = " < ".join(x for x in APP_ORDER if "firmware/app/" + x in mods)
            extra = [m for m in mods if app_index(m) is None]
            print("  %d %-12s %s: %s%s" % (rank, name, prefixes[0].rstrip("/"), listed,
                                          (" (not in APP_ORDER: %s)" % " ".join(extra)) if extra else ""))
        else:
            where = prefixes[0].rstrip("/") if prefixes[0].endswith("/") else os.path.dirname(prefixes[0])
            print("  %d %-12s %s: %s" % (rank, name, where, " ".join(os.path.basename(m) for m in mods)))
    n_inc = sum(len(v) for v in inc_edges.values())
    n_link = sum(len(v) for v in link_edges.values())
    print("graph: %d modules, %d include edges, %d link edges (%d host objects; %d symbols external: the HAL, "
          "libc)" % (len(nodes), n_inc, n_link, len(syms), len(external)))
    for c in circles:
        print("CIRCLE (%d modules): %s" % (len(c), " ".join(c)))
    for f in findings:
        print(f)
    print("circles: %d, forbidden edges: %d" % (len(circles), len(findings)))
    ok = not circles and not findings
    print("layers: %s" % ("ok" if ok else "FAILED"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
