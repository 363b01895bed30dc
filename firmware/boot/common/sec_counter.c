/* sec_counter.c - see sec_counter.h. */
#include "firmware/boot/common/sec_counter.h"

#include <stdbool.h>

#define ERASED 0xFFFFFFFFu

/* Walks the records: the highest whole value in *max, the offset of the
 * first wholly erased record (where the next one goes; f->bytes if none)
 * returned. A read failure counts as an unused record: it can not make
 * the minimum lower than the records read so far say, and a raise then
 * appends after it or fails. */
static uint32_t scan(const sec_counter_flash *f, uint32_t *max)
{
    *max = 0;
    for (uint32_t off = 0; off + SEC_COUNTER_RECORD_BYTES <= f->bytes; off += SEC_COUNTER_RECORD_BYTES) {
        uint32_t v, c;
        bool ok = f->read(f->ctx, off, &v) == 0 && f->read(f->ctx, off + 4u, &c) == 0;
        if (ok && v == ERASED && c == ERASED) {
            return off;
        }
        if (ok && c == ~v && v > *max) {
            *max = v;
        }
    }
    return f->bytes;
}

uint32_t sec_counter_get(const sec_counter_flash *f)
{
    uint32_t max;
    (void)scan(f, &max);
    return max;
}

int sec_counter_raise(const sec_counter_flash *f, uint32_t value)
{
    uint32_t max;
    uint32_t off = scan(f, &max);
    if (value <= max) {
        return 0;
    }
    if (value == ERASED || off + SEC_COUNTER_RECORD_BYTES > f->bytes) {
        return -1; /* 0xFFFFFFFF reads as erased; or full */
    }
    if (f->program(f->ctx, off, value) != 0 || f->program(f->ctx, off + 4u, ~value) != 0) {
        return -1;
    }
    return sec_counter_get(f) >= value ? 0 : -1;
}
