#!/bin/sh
# test-planted.sh - the gate's self-test: a copy of firmware/transport.c
# with a planted defect (tests/analysis/planted/defect.inc: an uninitialised
# read, an out-of-bounds index) must fail the gate with each tool naming the
# finding; the unchanged file must pass the same gate.
set -u
cd "$(dirname "$0")/../.." || exit 2
out=build/analyze/planted
mkdir -p "$out"
cat firmware/transport.c tests/analysis/planted/defect.inc > "$out/transport.c"
tools=cppcheck,clang-tidy,fanalyzer
fail=0

if python3 tests/analysis/analyze.py --only $tools --files firmware/transport.c > "$out/clean.txt" 2>&1; then
    echo "ok: firmware/transport.c passes the gate"
else
    echo "FAIL: the unchanged firmware/transport.c fails the gate:"; cat "$out/clean.txt"; fail=1
fi

if python3 tests/analysis/analyze.py --only $tools --files "$out/transport.c" > "$out/planted.txt" 2>&1; then
    echo "FAIL: the gate passed a planted defect:"; cat "$out/planted.txt"; fail=1
else
    echo "ok: the gate fails on the planted defect"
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
exit $fail
