# tests/cli/lib.sh - sourced by the command-line tests: counters and the
# "refused" check. Set B (the tool) and T (a scratch directory) first.
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }

# refused ARGS...: exit 2, empty stdout, exactly one stderr line
refused() {
    "$B" "$@" >"$T/out" 2>"$T/err"
    rc=$?
    lines=$(wc -l <"$T/err")
    if [ $rc -eq 2 ] && [ ! -s "$T/out" ] && [ "$lines" -eq 1 ]; then ok; else
        bad "refused $* (rc=$rc, stdout $(wc -c <"$T/out") bytes, stderr $lines lines: $(head -c 200 "$T/err"))"; fi
}
