#!/bin/sh
# .ci/install-deps.sh's logic, against stub dpkg-query / apt-get / sudo / id
# on PATH (nothing is installed for real; CI on a fresh machine does that):
# asks for exactly the missing packages, apt-get update once, nothing at all
# when none are missing, --check only reports, sudo when not root, a clear
# error without root or sudo, and the package list keeps every package the
# build needs (the analysis tools included).
set -u
cd "$(dirname "$0")/../.." || exit 2
S=$PWD/.ci/install-deps.sh
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
pass=0 fail=0
ok() { pass=$((pass + 1)); }
bad() { fail=$((fail + 1)); echo "FAIL: $*"; }

[ -x "$S" ] || { echo "FAIL: $S missing or not executable"; exit 1; }

# ---- the stubs: $T/bin (with the real tools) and $T/bare (nothing else)
mkdir -p "$T/bin" "$T/bare"
# dpkg-query -W -f=FORMAT PKG...: the packages named in $T/installed are
# "install ok installed", those in $T/removed "deinstall ok config-files",
# the rest unknown (dpkg prints nothing for them and exits 1)
cat >"$T/bin/dpkg-query" <<EOF
#!/bin/sh
echo "dpkg-query \$*" >>"$T/calls"
rc=0
for a in "\$@"; do
	case \$a in -*) continue ;; esac
	if grep -qx "\$a" "$T/installed"; then echo "\$a install ok installed"
	elif grep -qx "\$a" "$T/removed"; then echo "\$a deinstall ok config-files"
	else echo "dpkg-query: no packages found matching \$a" >&2; rc=1; fi
done
exit \$rc
EOF
cat >"$T/bin/apt-get" <<EOF
#!/bin/sh
echo "apt-get \$*" >>"$T/calls"
[ ! -f "$T/apt-fails" ]
EOF
cat >"$T/bin/sudo" <<EOF
#!/bin/sh
echo "sudo" >>"$T/calls"
exec "\$@"
EOF
cat >"$T/bin/id" <<EOF
#!/bin/sh
cat "$T/uid"
EOF
chmod +x "$T/bin/"*
for t in dpkg-query apt-get id; do ln -s "$T/bin/$t" "$T/bare/$t"; done
for t in grep env cat; do ln -s "$(command -v $t)" "$T/bare/$t"; ln -sf "$(command -v $t)" "$T/bin/$t"; done
BIN=$T/bin:$PATH

# run [PATH] ARGS: the script with that PATH; rc, $T/out, $T/err, $T/calls
run() {
	p=$1
	shift
	: >"$T/calls"
	PATH=$p /bin/sh "$S" "$@" >"$T/out" 2>"$T/err"
	rc=$?
}
all=$(PATH=$BIN /bin/sh "$S" --list)
echo 0 >"$T/uid"
: >"$T/removed"

# 1. the list keeps the packages the build, the tests and the analysis need
for p in make gcc libc6-dev libgsl-dev libcmocka-dev python3 gnuplot-nox gcc-arm-none-eabi \
	binutils-arm-none-eabi python3-unicorn python3-capstone python3-pyelftools qemu-system-arm \
	qemu-system-x86 busybox-static can-utils python3-can python3-canmatrix clang libclang-rt-14-dev \
	libssl-dev libsodium-dev openssl libunicorn-dev libcapstone-dev python3-cryptography cppcheck clang-tidy frama-c-base clang-format; do
	echo "$all" | grep -qx "$p" && ok || bad "--list lacks $p"
done

# 2. all present: exit 0, silent, one dpkg-query, no apt-get
echo "$all" >"$T/installed"
run "$BIN"
[ $rc -eq 0 ] && [ ! -s "$T/out" ] && [ ! -s "$T/err" ] && ok || bad "all present: rc $rc, '$(cat "$T/out" "$T/err")'"
[ "$(grep -c '^dpkg-query' "$T/calls")" -eq 1 ] && ok || bad "all present: dpkg-query calls: $(cat "$T/calls")"
grep -q '^apt-get' "$T/calls" && bad "all present: apt-get ran: $(cat "$T/calls")" || ok
run "$BIN" --check
[ $rc -eq 0 ] && [ ! -s "$T/out" ] && ok || bad "--check, all present: rc $rc"

# 3. three missing (one never installed, one removed with its config
#    left, one unknown to dpkg): exactly those, update once, then install
echo "$all" | grep -vx -e libgsl-dev -e cppcheck -e frama-c-base >"$T/installed"
echo cppcheck >"$T/removed"
run "$BIN"
want="apt-get update
apt-get install -y --no-install-recommends libgsl-dev cppcheck frama-c-base"
[ $rc -eq 0 ] && ok || bad "missing: rc $rc: $(cat "$T/err")"
got=$(grep '^apt-get' "$T/calls")
[ "$got" = "$want" ] && ok || bad "missing: apt-get calls '$got', want '$want'"
grep -q "libgsl-dev cppcheck frama-c-base" "$T/out" && ok || bad "missing: does not say which: '$(cat "$T/out")'"
grep -q '^sudo' "$T/calls" && bad "root: used sudo" || ok

# 4. --check: names them, exit 1, installs nothing
run "$BIN" --check
[ $rc -eq 1 ] && grep -q "missing Debian packages: libgsl-dev cppcheck frama-c-base$" "$T/out" && ok ||
	bad "--check: rc $rc, '$(cat "$T/out")'"
grep -q '^apt-get' "$T/calls" && bad "--check ran apt-get" || ok

# 5. not root: through sudo
echo 1000 >"$T/uid"
run "$BIN"
[ $rc -eq 0 ] && [ "$(grep -c '^sudo' "$T/calls")" -eq 2 ] && ok || bad "not root: rc $rc, calls: $(cat "$T/calls")"
got=$(grep '^apt-get' "$T/calls")
[ "$got" = "$want" ] && ok || bad "not root: apt-get calls '$got'"

# 6. not root, no sudo: a clear message naming the packages, exit 3
run "$T/bare"
[ $rc -eq 3 ] && grep -q "not root and no sudo" "$T/err" && grep -q "frama-c-base" "$T/err" && ok ||
	bad "no sudo: rc $rc, '$(cat "$T/err")'"
grep -q '^apt-get' "$T/calls" && bad "no sudo: apt-get ran" || ok

# 7. apt-get fails: exit 3 with a message
echo 0 >"$T/uid"
touch "$T/apt-fails"
run "$BIN"
[ $rc -eq 3 ] && grep -q "apt-get failed" "$T/err" && ok || bad "apt-get fails: rc $rc, '$(cat "$T/err")'"
rm -f "$T/apt-fails"

# 8. bad usage
run "$BIN" --bogus
[ $rc -eq 2 ] && [ "$(wc -l <"$T/err")" -eq 1 ] && ok || bad "--bogus: rc $rc"

# 9. make: sim and test run it before anything else, NO_DEPS=1 skips it
#    (make -n: a dry run; every package missing and apt-get failing)
: >"$T/installed"
: >"$T/removed"
: >"$T/calls"
touch "$T/apt-fails"
PATH=$BIN env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make -n NO_DEPS= sim >"$T/out" 2>&1
rc=$?
[ $rc -ne 0 ] && grep -q "missing" "$T/out" && [ "$(grep -c '^apt-get' "$T/calls")" -ge 1 ] && ok ||
	bad "make -n sim with packages missing (apt-get failing): rc $rc, $(tail -2 "$T/out")"
: >"$T/calls"
PATH=$BIN env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make -n NO_DEPS=1 sim >"$T/out" 2>&1
rc=$?
[ $rc -eq 0 ] && [ ! -s "$T/calls" ] && ok || bad "make -n NO_DEPS=1 sim: rc $rc, calls $(cat "$T/calls")"

echo "install-deps: $pass passed, $fail failed"
[ "$fail" -eq 0 ]
