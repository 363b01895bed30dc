/* twin_load.c - the loader: an Intel HEX file (twin_hex.c reads it)
 * programmed into the twin's flash as OpenOCD's "program" writes it (each
 * sector the file touches erased first, the other sectors kept; OTP
 * bytes programmed over what they hold). See twin_load_hex in twin.h. */
#include <stdio.h>

#include "host-sim/twin/twin.h"
#include "host-sim/twin/twin_hex.h"

int twin_load_hex(twin *t, const char *path, char *err, size_t errlen)
{
    twin_mcu *m = twin_chip(t);
    twin_hex h;
    if (twin_hex_read(path, &h, err, errlen) != 0) {
        return -1;
    }
    bool erase[TWIN_FLASH_SECTORS] = {false};
    for (unsigned i = 0; i < h.count; i++) {
        const twin_hex_seg *s = &h.seg[i];
        bool in_main = s->addr >= TWIN_FLASH_BASE && s->addr + s->len <= TWIN_FLASH_BASE + TWIN_FLASH_SIZE;
        bool in_otp = s->addr >= TWIN_OTP_PAGE && s->addr + s->len <= TWIN_OTP_LOCK + 16u;
        if (!in_main && !in_otp) {
            snprintf(err, errlen, "%s: data at 0x%08X..0x%08X outside the flash", path, s->addr, s->addr + s->len);
            twin_hex_free(&h);
            return -1;
        }
        if (in_main) {
            for (uint32_t o = 0; o < s->len; o++) {
                uint32_t st, sz;
                int n = twin_flash_sector_of(s->addr + o - TWIN_FLASH_BASE, &st, &sz);
                if (n >= 0) {
                    erase[n] = true;
                }
            }
        }
    }
    for (unsigned n = 0; n < TWIN_FLASH_SECTORS; n++) {
        if (erase[n]) {
            twin_flash_erase_now(m, n);
        }
    }
    for (unsigned i = 0; i < h.count; i++) {
        twin_flash_load(m, h.seg[i].addr, h.seg[i].data, h.seg[i].len);
    }
    twin_hex_free(&h);
    return 0;
}
