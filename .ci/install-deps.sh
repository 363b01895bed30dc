#!/bin/sh
# install-deps.sh - the Debian 12 packages the build and the tests need:
# installs those missing, says which, and is quiet when none are.
#
#   .ci/install-deps.sh           install what is missing (apt-get update
#                                 once first; sudo if not root)
#   .ci/install-deps.sh --check   only say what is missing; exit 1 if any
#   .ci/install-deps.sh --list    print the package list
#
# Used by .ci/run and by `make sim` / `make test` (skip with NO_DEPS=1).
# Exit status: 0 all present (or installed), 1 some missing (--check),
# 2 bad usage, 3 could not install (no root and no sudo, or apt-get failed).
# dpkg-query, apt-get and sudo are taken from PATH (the test,
# tests/cli/test_install_deps.sh, puts stubs there).
set -u

# What needs each (README.md, "Packages"):
#   make gcc libc6-dev                  the host build
#   libgsl-dev                          the model's numerics (static libs too: host-sim in the test VM)
#   libcmocka-dev                       the C tests
#   python3                             the CLI and end-to-end tests (/usr/bin/python3)
#   gnuplot-nox                         make plots, make sim's figure, feeder-model fit --plot
#   gcc-arm-none-eabi binutils-arm-none-eabi
#                                       the board images, their budget checks, bench-cm4
#   python3-unicorn python3-capstone python3-pyelftools
#                                       make bench: control_tick's instructions on a Cortex-M4
#   qemu-system-arm                     the emulated board's end-to-end test
#   qemu-system-x86 busybox-static can-utils
#                                       SocketCAN tests in a VM (this kernel has no CAN);
#                                       the VM's kernel is fetched with apt-get download
#   python3-can python3-canmatrix       python-can end-to-end tests, the DBC test
#   clang libclang-rt-14-dev            libFuzzer (the SLCAN, frame-handler and verifier fuzzers)
#   libssl-dev libsodium-dev openssl    the signature verifier's references (tests/crypto/):
#                                       OpenSSL's libcrypto and command, libsodium; mkimage
#                                       signs the images with libcrypto, the build makes its
#                                       development key with the command
#   python3-cryptography                the tests' second signer (tests/e2e/mkupdate.py, the
#                                       boot fuzz harness's seeds)
#   libunicorn-dev libcapstone-dev      the register-level twin (host-sim/twin/): the CPU,
#                                       the instruction decoding of its cycle model
#   cppcheck clang-tidy frama-c-base    make analyze: the static-analysis gates
#   clang-format                        make analyze: the formatting check (.clang-format)
PACKAGES="
make gcc libc6-dev
libgsl-dev
libcmocka-dev
python3
gnuplot-nox
gcc-arm-none-eabi binutils-arm-none-eabi
python3-unicorn python3-capstone python3-pyelftools
qemu-system-arm
qemu-system-x86 busybox-static can-utils
python3-can python3-canmatrix
clang libclang-rt-14-dev
libssl-dev libsodium-dev openssl
libunicorn-dev libcapstone-dev
python3-cryptography
cppcheck clang-tidy frama-c-base
clang-format
"

mode=install
case ${1-} in
'') ;;
--check) mode=check ;;
--list) mode=list ;;
*) echo "install-deps: unknown option '$1' (use --check or --list)" >&2; exit 2 ;;
esac
[ $# -le 1 ] || { echo "install-deps: one option at most" >&2; exit 2; }

if [ "$mode" = list ]; then
    for p in $PACKAGES; do echo "$p"; done
    exit 0
fi

command -v dpkg-query >/dev/null 2>&1 || {
    echo "install-deps: no dpkg-query: not a Debian system; install the equivalents of:" $PACKAGES >&2
    exit 3
}

# One dpkg-query for the whole list (cheap: this runs before every make sim).
# A package dpkg has never heard of is not printed at all, so look each up.
# shellcheck disable=SC2086
status=$(dpkg-query -W -f='${Package} ${Status}\n' $PACKAGES 2>/dev/null)
missing=""
for p in $PACKAGES; do
    echo "$status" | grep -q "^$p install ok installed\$" || missing="$missing $p"
done
[ -n "$missing" ] || exit 0

if [ "$mode" = check ]; then
    echo "install-deps: missing Debian packages:$missing"
    exit 1
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1; then
        SUDO="sudo"
    else
        echo "install-deps: missing Debian packages:$missing" >&2
        echo "install-deps: not root and no sudo: as root, run apt-get update && apt-get install$missing" >&2
        exit 3
    fi
fi
echo "install-deps: installing the missing Debian packages:$missing"
# shellcheck disable=SC2086
if ! $SUDO apt-get update || ! $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends $missing; then
    echo "install-deps: apt-get failed; as root, run apt-get update && apt-get install$missing" >&2
    exit 3
fi
