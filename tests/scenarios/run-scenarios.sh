#!/bin/sh
# The regression scenarios: each tests/scenarios/*.scn through host-sim,
# whose `expect` lines hold the expected figures; a failed check makes
# host-sim exit 1. A line "# args: ..." gives extra host-sim options.
# Prints N passed, N failed; exits 1 if any failed.
cd "$(dirname "$0")/../.." || exit 2
SIM=${HOST_SIM:-build/host/host-sim}
pass=0
fail=0
for scn in tests/scenarios/*.scn; do
    args=$(sed -n 's/^# args: //p' "$scn")
    # shellcheck disable=SC2086
    if out=$($SIM --scenario "$scn" $args --json 2>&1); then
        pass=$((pass + 1))
        echo "ok   $scn"
    else
        fail=$((fail + 1))
        echo "FAIL $scn"
        echo "$out" | sed 's/^/     /'
    fi
done
# and the checks bite: these must fail (exit 1), or be refused (exit 2)
for scn in tests/scenarios/must-fail/*.scn; do
    args=$(sed -n 's/^# args: //p' "$scn")
    # shellcheck disable=SC2086
    $SIM --scenario "$scn" $args >/dev/null 2>&1
    rc=$?
    want=1
    case "$scn" in *malformed*) want=2 ;; esac
    if [ "$rc" -eq "$want" ]; then
        pass=$((pass + 1))
        echo "ok   $scn (exit $rc, as it must)"
    else
        fail=$((fail + 1))
        echo "FAIL $scn: exit $rc, want $want"
    fi
done
echo "scenarios: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
