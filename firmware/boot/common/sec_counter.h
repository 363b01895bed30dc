/* sec_counter.h - the board's minimum security counter, as a monotonic
 * record in flash (or RAM with flash semantics): a region that is never
 * erased by the firmware, filled from its start with 8-byte records
 * { u32 value, u32 ~value } (little-endian). The minimum is the highest
 * value of a whole record (check == ~value), 0 when there is none.
 *
 * Raising it appends a record after the last used one: value first, then
 * its check, each word programmed once from erased. Nothing is ever
 * erased or overwritten, so a power cut can not lower the minimum: a cut
 * leaves the new record partial (value programmed, check erased or
 * partly programmed: programming only clears bits, so a partial check
 * never equals ~value) and ignored, every older record whole. The next
 * raise goes after the partial one. The region ends the log: when it is
 * full, a raise fails and the minimum stays (a 128 KiB sector holds
 * 16 384 raises; one is spent only when an image with a higher counter
 * confirms).
 *
 * Used by the bootloaders (over their flash drivers), the boards' image
 * HALs (hal_image_min_counter, hal_image_raise_counter) and host-sim.
 * Contexts: any but TICK; every loop bounded by the region (a read stops
 * at the first erased record). No allocation. */
#ifndef BOOT_SEC_COUNTER_H
#define BOOT_SEC_COUNTER_H

#include <stdint.h>

enum { SEC_COUNTER_RECORD_BYTES = 8 };

typedef struct {
    void *ctx;
    uint32_t bytes; /* the region's size, a multiple of SEC_COUNTER_RECORD_BYTES */
    /* 4 bytes at off (a multiple of 4) from the region's start: 0 / -1 */
    int (*read)(void *ctx, uint32_t off, uint32_t *word);
    /* one word at off, from erased: 0, or -1 (it did not read back) */
    int (*program)(void *ctx, uint32_t off, uint32_t word);
} sec_counter_flash;

/* The minimum: the highest whole record's value, 0 if none (new flash). */
uint32_t sec_counter_get(const sec_counter_flash *f);

/* Raises the minimum to value: nothing to do (0) if it is not above the
 * present one; else a record appended. 0, or -1 (the region is full or
 * a word did not program: the minimum is what sec_counter_get says). */
int sec_counter_raise(const sec_counter_flash *f, uint32_t value);

#endif
