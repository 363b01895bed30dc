#!/bin/sh
# check-budget.sh ELF [FLASH_MAX [RAM_MAX]]
#
# Fails unless the bare-metal image ELF
#   - uses less than FLASH_MAX bytes of flash (default 65536 = 64 KiB): every
#     allocated section with contents (code, constants, the vector table, the
#     initial values of .data);
#   - uses less than RAM_MAX bytes of RAM (default 16384 = 16 KiB): every
#     allocated section in 0x20000000..0x2001FFFF (.data, .bss, the stack,
#     .noinit);
#   - has no heap: no malloc, free, calloc, realloc, _sbrk (or their
#     reentrant _r forms);
#   - has no floating point: no soft-float helpers (__aeabi_f*, __aeabi_d*,
#     __aeabi_[u][il]2f/2d, __aeabi_cf*/cd*, __addsf3, __floatsidf, __fixdfsi,
#     __extendsfdf2, ...) and no VFP instruction (any v* mnemonic in the
#     disassembly: vmov, vadd, vmul, vldr, vstr, vpush, vcvt, vmrs, ...).
# Prints what it measured. Uses $ARM_PREFIX (default arm-none-eabi-) readelf,
# nm and objdump.
set -eu

if [ $# -lt 1 ] || [ $# -gt 3 ]; then
    echo "usage: $0 ELF [FLASH_MAX [RAM_MAX]]" >&2
    exit 2
fi
elf=$1
flash_max=${2:-65536}
ram_max=${3:-16384}
p=${ARM_PREFIX:-arm-none-eabi-}

if [ ! -f "$elf" ]; then
    echo "check-budget: $elf: no such file" >&2
    exit 2
fi

fail=0

# Section table: name type address size flags, for every section.
sizes=$("${p}readelf" -SW "$elf" | sed -n 's/^ *\[ *[0-9]*\] //p' | awk '
    function hex(s,   i, c, v) {
        v = 0
        s = tolower(s)
        for (i = 1; i <= length(s); i++) {
            c = index("0123456789abcdef", substr(s, i, 1))
            v = v * 16 + c - 1
        }
        return v
    }
    # fields: name type addr off size es flags lk inf al (flags may be empty)
    NF >= 9 {
        type = $2; addr = hex($3); size = hex($5)
        flags = (NF >= 10) ? $7 : ""
        if (index(flags, "A") == 0) next
        if (type != "NOBITS") flash += size
        if (addr >= 536870912 && addr < 536870912 + 131072) ram += size
    }
    END { printf "%d %d\n", flash, ram }')
flash=${sizes% *}
ram=${sizes#* }

echo "check-budget: $elf"
echo "  flash $flash bytes ($((flash * 100 / flash_max))% of $flash_max)"
echo "  RAM   $ram bytes ($((ram * 100 / ram_max))% of $ram_max, stack included)"
if [ "$flash" -ge "$flash_max" ]; then
    echo "  FAIL: flash $flash >= $flash_max" >&2
    fail=1
fi
if [ "$ram" -ge "$ram_max" ]; then
    echo "  FAIL: RAM $ram >= $ram_max" >&2
    fail=1
fi

syms=$("${p}nm" "$elf" | awk 'NF >= 2 { print $NF }' | sort -u)

heap=$(printf '%s\n' "$syms" | grep -E '^_?(malloc|free|calloc|realloc|sbrk|_sbrk|memalign|_malloc_r|_free_r|_calloc_r|_realloc_r|_sbrk_r)$' || true)
if [ -n "$heap" ]; then
    echo "  FAIL: heap symbols:" $heap >&2
    fail=1
else
    echo "  no heap"
fi

fp=$(printf '%s\n' "$syms" | grep -E '^__aeabi_(f|d|c[fd]|u?[il]2[fd])|^__([a-z]+[sdxt]f[0-9]?|fix(uns)?[sdxt]f[a-z]+|float(un)?[sdt]i[sdxt]f|extend[sdxt]f[sdxt]f2|trunc[sdxt]f[sdxt]f2)$' || true)
vfp=$("${p}objdump" -d "$elf" | awk -F'\t' '$3 ~ /^v[a-z]/ { n++; if (n <= 5) print "    " $0 } END { if (n) print "    (" n " VFP instructions)" }')
if [ -n "$fp" ]; then
    echo "  FAIL: floating-point helpers:" $fp >&2
    fail=1
fi
if [ -n "$vfp" ]; then
    echo "  FAIL: VFP instructions:" >&2
    echo "$vfp" >&2
    fail=1
fi
if [ -z "$fp" ] && [ -z "$vfp" ]; then
    echo "  no floating point"
fi

if [ $fail -ne 0 ]; then
    echo "check-budget: FAILED" >&2
    exit 1
fi
echo "check-budget: ok"
