#!/bin/sh
# test-planted.sh - the gate's self-test: a copy of firmware/tick/transport.c
# with a planted defect (tests/analysis/planted/defect.inc: an uninitialised
# read, an out-of-bounds index) must fail the gate with each tool naming the
# finding; the unchanged file must pass the same gate. The same for the
# formatting check with a line clang-format would write otherwise. stack.py
# must name each defect of a planted call graph, and layers.py each planted
# back-edge, circle and reach of a copy of the tree
# (tests/analysis/planted/layers/README). Each tool runs once, on the
# planted copy and the unchanged file side by side. CPU: about 3 s cold.
set -u
cd "$(dirname "$0")/../.." || exit 2
# Debian's python3, as make test's runner (the one on the PATH may be a
# version manager's shim: half a CPU second a call)
PY=/usr/bin/python3
[ -x "$PY" ] || PY=python3
out=build/analyze/planted
mkdir -p "$out"
cat firmware/tick/transport.c tests/analysis/planted/defect.inc > "$out/transport.c"
fail=0

# One run of the three tools that must catch the defects, on the unchanged
# file and the planted copy side by side: it must fail, every new finding
# must be in the copy (so the unchanged file passes the same gate), and each
# tool must name its defect.
if $PY tests/analysis/analyze.py --only cppcheck,clang-tidy,fanalyzer --files firmware/tick/transport.c "$out/transport.c" \
        > "$out/planted.txt" 2>&1; then
    echo "FAIL: the gate passed a planted defect:"; cat "$out/planted.txt"; fail=1
else
    echo "ok: the gate fails on the planted defect"
fi
if grep "^NEW " "$out/planted.txt" | grep -v "^NEW [a-z-]*: $out/transport.c:" | grep -q .; then
    echo "FAIL: the unchanged firmware/tick/transport.c fails the gate (or a tool failed):"
    grep "^NEW " "$out/planted.txt" | grep -v "^NEW [a-z-]*: $out/transport.c:"; fail=1
else
    echo "ok: firmware/tick/transport.c passes the gate"
fi
# each tool names it (the check ids these versions use)
for want in "cppcheck: $out/transport.c:.*\[[a-zA-Z]*[Uu]ninitvar\]" \
            "cppcheck: $out/transport.c:.*\[arrayIndexOutOfBounds\]" \
            "clang-tidy: $out/transport.c:.*\[clang-analyzer-" \
            "fanalyzer: $out/transport.c:.*\[-Wanalyzer-use-of-uninitialized-value\]"; do
    if grep -q "^NEW $want" "$out/planted.txt"; then
        echo "ok: named: $(grep "^NEW $want" "$out/planted.txt" | head -1)"
    else
        echo "FAIL: no finding matching '$want'"; fail=1
    fi
done
[ $fail -eq 0 ] || { echo "--- gate output:"; cat "$out/planted.txt"; }

# the formatting check, the same way: firmware/tick/transport.c passes it, a
# copy with one line as clang-format would not write it fails it, named
{ cat firmware/tick/transport.c; printf 'int32_t transport_planted_fmt(int32_t a);\nint32_t transport_planted_fmt(int32_t a) { if (a>0) { return a; } return -a; }\n'; } \
    > "$out/transport_fmt.c"
if $PY tests/analysis/analyze.py --only format --files firmware/tick/transport.c "$out/transport_fmt.c" \
        > "$out/format-planted.txt" 2>&1; then
    echo "FAIL: the formatting check passed a file clang-format would change:"; cat "$out/format-planted.txt"; fail=1
elif grep "^NEW " "$out/format-planted.txt" | grep -v "^NEW format: $out/transport_fmt.c:" | grep -q .; then
    echo "FAIL: the unchanged firmware/tick/transport.c fails the formatting check:"; cat "$out/format-planted.txt"; fail=1
elif grep -q "^NEW format: $out/transport_fmt.c:[0-9]*: \[clang-format\]" "$out/format-planted.txt"; then
    echo "ok: firmware/tick/transport.c passes the formatting check"
    echo "ok: named: $(grep "^NEW format:" "$out/format-planted.txt" | head -1)"
else
    echo "FAIL: the formatting check failed without naming $out/transport_fmt.c:"; cat "$out/format-planted.txt"; fail=1
fi

# the stack checker on a planted call graph (tests/analysis/planted/stack/)
cp tests/analysis/planted/stack/planted.ci "$out/planted.ci"
if $PY tests/analysis/stack.py stm32f405-feeder boards/stm32f405-feeder/feeder.ld "$out/planted.o" \
        > "$out/stack.txt" 2>&1; then
    echo "FAIL: stack.py passed the planted call graph"; cat "$out/stack.txt"; fail=1
fi
for want in "recursion: Reset_Handler -> main -> walk -> walk" "worst case .* over the budget" \
            "dynamic frame in CAN1_RX0_IRQHandler" "unresolved indirect call in CAN1_TX_IRQHandler" \
            "unknown frame: control_tick" "handler CAN1_SCE_IRQHandler not in" \
            "root stm32f4_fault_handler not in"; do
    if grep -q "FINDING: $want" "$out/stack.txt"; then
        echo "ok: stack.py names: $(grep "FINDING: $want" "$out/stack.txt" | head -1 | sed 's/^ *FINDING: //')"
    else
        echo "FAIL: stack.py did not report '$want'"; fail=1
    fi
done
[ $fail -eq 0 ] || { echo "--- stack.py output:"; cat "$out/stack.txt"; }
# the layer check: the tree passes; a copy with planted edges fails, each named
objs="${AN_LINK_OBJS:-}"
if [ -z "$objs" ]; then # run alone: the host objects whose source still exists
    for o in build/host/obj/firmware/*.o build/host/obj/firmware/*/*.o build/host/obj/firmware/boot/*/*.o; do
        s=${o#build/host/obj/}
        [ -f "${s%.o}.c" ] && objs="$objs $o"
    done
fi
if $PY tests/analysis/layers.py --objects $objs > "$out/layers-clean.txt" 2>&1; then
    echo "ok: the tree passes the layer check"
else
    echo "FAIL: the tree fails the layer check:"; cat "$out/layers-clean.txt"; fail=1
fi
lt="$out/layers-tree"
rm -rf "$lt" && mkdir -p "$lt/obj/firmware/tick"
cp -r firmware hal "$lt/"
printf '#include "firmware/app/limits.h"\n' >> "$lt/firmware/store/config.c"
printf '#include "firmware/tick/control.h"\n' >> "$lt/firmware/app/supervisor.c"
printf '#include "firmware/store/config.h"\n' >> "$lt/firmware/boot/core/boot_config.c"
gcc -std=c11 -c tests/analysis/planted/layers/back_edge.c -o "$lt/obj/firmware/tick/back_edge.o"
if $PY tests/analysis/layers.py --root "$lt" --objects $objs "$lt/obj/firmware/tick/back_edge.o" \
        > "$out/layers-planted.txt" 2>&1; then
    echo "FAIL: the layer check passed planted back-edges"; cat "$out/layers-planted.txt"; fail=1
else
    echo "ok: the layer check fails on the planted edges"
fi
for want in "FORBIDDEN include edge firmware/store/config -> firmware/app/limits: layer order" \
            "CIRCLE .*firmware/app/limits .*firmware/store/config" \
            "FORBIDDEN include edge firmware/app/supervisor -> firmware/tick/control: outside tick/ only tick.h" \
            "FORBIDDEN include edge firmware/boot/core/boot_config -> firmware/store/config: the bootloader's reach" \
            "FORBIDDEN link edge firmware/tick/back_edge -> firmware/app/supervisor: layer order:.*sup_set_flag"; do
    if grep -q "^$want" "$out/layers-planted.txt"; then
        echo "ok: layers.py names: $(grep "^$want" "$out/layers-planted.txt" | head -1)"
    else
        echo "FAIL: layers.py did not report '$want'"; fail=1
    fi
done
[ $fail -eq 0 ] || { echo "--- layers.py output:"; cat "$out/layers-planted.txt"; }
exit $fail
