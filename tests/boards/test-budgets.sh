#!/bin/sh
# make test: the board image's budgets (flash < 64 KiB, RAM < 16 KiB, no
# heap, no floating point: boards/check-budget.sh), and proof that the
# check bites: an image with a soft-float call and one with a heap must
# fail it.
set -u
cd "$(dirname "$0")/../.." || exit 2
fail=0
if make -s firmware-budget BOARD=stm32f405-feeder; then
    echo "ok   stm32f405-feeder within its budgets"
else
    echo "FAIL stm32f405-feeder over a budget"
    fail=1
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cat >"$tmp/float.c" <<'C'
volatile double x = 3.0;
void _start(void) { x = x / 7.0; for (;;) {} }
C
cat >"$tmp/heap.c" <<'C'
void *malloc(unsigned n);
void *volatile p;
void _start(void) { p = malloc(16); for (;;) {} }
void *malloc(unsigned n) { static char pool[64]; (void)n; return pool; }
C
for bad in float heap; do
    if ! arm-none-eabi-gcc -mcpu=cortex-m4 -mthumb -mfloat-abi=soft -O1 -nostartfiles -nostdlib \
        -Wl,-Ttext=0x08000000 -Wl,-Tdata=0x20000000 "$tmp/$bad.c" -lgcc -o "$tmp/$bad.elf" 2>"$tmp/err"; then
        echo "FAIL could not build the $bad probe:"; cat "$tmp/err"; fail=1; continue
    fi
    if sh boards/check-budget.sh "$tmp/$bad.elf" >"$tmp/out" 2>&1; then
        echo "FAIL check-budget passed an image with $bad:"; cat "$tmp/out"; fail=1
    else
        echo "ok   check-budget refuses an image with $bad ($(grep -m1 FAIL "$tmp/out" | sed "s/^ *//"))"
    fi
done
[ "$fail" -eq 0 ]
