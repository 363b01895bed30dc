#!/bin/sh
# feederctl's command line, without a bus: for every command its help lists,
# `feederctl CMD --help` (exit 0, its usage on stdout, nothing on stderr),
# an unknown option, an option without its value, a command with the wrong
# words: each refused with exit status 2, one line on stderr naming what is
# wrong, nothing on stdout and nothing sent (--can points at a port where
# nothing listens: a connect would exit 4). The table itself is
# tests/cli/test_feederctl_table.c's.
set -u
B=${FEEDERCTL:-build/host/feederctl}
. "$(dirname "$0")/../lib/lib.sh"
[ -x "$B" ] || { echo "FAIL: $B not built (make $B)"; exit 1; }
PORT=$(tl_free_port)
NOHOST=slcan-tcp:127.0.0.1:$PORT

# refused_with TEXT ARGS...: refused (lib.sh), and the line contains TEXT
refused_with() {
    want=$1; shift
    refused "$@"
    grep -qF -- "$want" "$T/err" || bad "$*: '$(cat "$T/err")' does not say '$want'"
}

# the help: exit 0, the usage first, the commands listed
"$B" --help >"$T/help" 2>"$T/err"
rc=$?
if [ $rc -eq 0 ] && [ ! -s "$T/err" ] && head -1 "$T/help" | grep -q "^usage: feederctl"; then ok; else
    bad "--help: rc=$rc, $(head -2 "$T/help") $(cat "$T/err")"; fi
# the commands: the first word of each line of the list (marked ' *' or '  ')
sed -n '/^commands/,/^[^ ]/p' "$T/help" | sed -n 's/^ [ *]\([a-z][a-z-]*\).*/\1/p' >"$T/commands"
n=$(wc -l <"$T/commands")
[ "$n" -ge 27 ] && ok || bad "--help lists $n commands: $(tr '\n' ' ' <"$T/commands")"
"$B" -h >"$T/h" 2>&1 && cmp -s "$T/h" "$T/help" && ok || bad "-h is not --help"
"$B" --help status >"$T/h" 2>&1 && head -2 "$T/h" | grep -q "^       status" && ok || bad "--help status: $(head -2 "$T/h")"

while read -r c; do
    # CMD --help (after the session's options too, as -h)
    for args in "$c --help" "--can $NOHOST --node 3 $c -h"; do
        # shellcheck disable=SC2086
        "$B" $args >"$T/out" 2>"$T/err"
        rc=$?
        if [ $rc -eq 0 ] && [ ! -s "$T/err" ] && head -1 "$T/out" | grep -q "^usage: feederctl" &&
            grep -q "^       $c\( \|$\)" "$T/out" && grep -q "^exit status: 0 ok" "$T/out"; then ok; else
            bad "$args: rc=$rc: $(head -3 "$T/out") $(cat "$T/err")"; fi
    done
    refused_with "unknown option '--no-such-flag'" --can "$NOHOST" "$c" --no-such-flag
    refused_with "--timeout-ms needs a value" --can "$NOHOST" "$c" --timeout-ms
    if [ "$c" != flash ]; then
        refused_with "$c: --no-reset belongs to 'flash'" --can "$NOHOST" "$c" --no-reset
    fi
done <"$T/commands"
refused_with "flash: needs FILE.update" --can "$NOHOST" flash --no-reset

# the session's options, before or after the command
refused_with "unknown option '--no-such-flag'" --no-such-flag --can "$NOHOST" status
refused_with "--node: expected 0..63, got 'x'" --can "$NOHOST" --node x status
refused_with "--node: expected 0..63, got '64'" --can "$NOHOST" status --node 64
refused_with "--timeout-ms: expected 1..60000, got '0'" --can "$NOHOST" --timeout-ms 0 status
refused_with "--bitrate: expected 125000, 250000, 500000 or 1000000, got '300000'" --can "$NOHOST" --bitrate 300000 status
refused_with "missing --can TRANSPORT" status
refused_with "--can: expected socketcan:IFACE" --can nonsense status
refused_with "--can: expected socketcan:IFACE" --can slcan-tcp:127.0.0.1:99999 status

# commands, and their words
refused_with "no command" --can "$NOHOST"
refused_with "unknown command 'frobnicate'" --can "$NOHOST" frobnicate
refused_with "unknown command 'frobnicate'" frobnicate --help
refused_with "unknown option '--wat'" --can "$NOHOST" --wat status
refused_with "--voltage given twice" --can "$NOHOST" set --voltage 1 --voltage 1 --freq 250
refused_with "set: needs --voltage V and --freq F" --can "$NOHOST" set --voltage 150
refused_with "start: unexpected argument 'now'" --can "$NOHOST" start now
refused_with "get: needs PARAM" --can "$NOHOST" get
refused_with "status: --csv belongs to 'monitor' and 'sweep'" --can "$NOHOST" status --csv
refused_with "info: needs one node (--node 1..63)" --can "$NOHOST" --node 0 info
refused_with "too many arguments ('e')" --can "$NOHOST" a b c d e
# the hint names the command's help once the command is known
refused_with "(feederctl set --help)" --can "$NOHOST" set --voltage 150
refused_with "(feederctl --help)" --can "$NOHOST" frobnicate

# arguments right, nothing listening: the connect fails (4), after the checks
"$B" --can "$NOHOST" status >"$T/out" 2>"$T/err"
rc=$?
[ $rc -eq 4 ] && grep -q "connect" "$T/err" && ok || bad "status with no host: rc=$rc $(cat "$T/err")"

tl_end
