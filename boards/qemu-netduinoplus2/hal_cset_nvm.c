/* hal_cset_nvm.c - hal_cset_nvm.h on two RAM slots with flash semantics,
 * as hal_nvm.c does for the configuration (QEMU does not model the flash
 * interface): erase sets a slot to 0xFF, programming only clears bits.
 * In .cset_slots (qemu.ld: QEMU's SRAM beyond the chip's 128 KiB, never
 * zeroed), so a stored coefficient set survives hal_system_reset() but not
 * a restart of QEMU (the first boot finds no magic and erases both).
 * Refused while the outputs are enabled, as on the real board. */
#include <stddef.h>
#include <stdint.h>

#include "hal_cset_nvm.h"
#include "hal_pwm.h"
#include "qemu_board.h"

enum { SLOT_BYTES = 10752 };             /* a record: 64 + the 10476-byte image + 8 + 128 = 10676 (coeff_store.h) */
#define CSET_MAGIC 0x43534551u           /* "QESC" */

typedef struct {
    uint32_t words[HAL_CSET_SLOTS][SLOT_BYTES / 4];
    uint32_t magic;
} ram_slots;

__attribute__((section(".cset_slots"), aligned(8))) static ram_slots cset;

void qemu_cset_init(void)
{
    if (cset.magic == CSET_MAGIC)
        return;
    for (unsigned s = 0; s < HAL_CSET_SLOTS; s++)
        for (unsigned w = 0; w < SLOT_BYTES / 4; w++)
            cset.words[s][w] = 0xFFFFFFFFu;
    cset.magic = CSET_MAGIC;
}

uint32_t hal_cset_slot_size(void)
{
    return SLOT_BYTES;
}

static bool in_slot(unsigned slot, uint32_t offset, uint32_t len)
{
    return slot < HAL_CSET_SLOTS && offset <= SLOT_BYTES && len <= SLOT_BYTES - offset;
}

int hal_cset_erase(unsigned slot)
{
    if (slot >= HAL_CSET_SLOTS || hal_pwm_enabled())
        return -1;
    for (unsigned w = 0; w < SLOT_BYTES / 4; w++)
        cset.words[slot][w] = 0xFFFFFFFFu;
    return 0;
}

int hal_cset_program(unsigned slot, uint32_t offset, const void *data, uint32_t len)
{
    if (!in_slot(slot, offset, len) || ((offset | len) & 3u) || hal_pwm_enabled())
        return -1;
    const uint8_t *src = data;
    for (uint32_t i = 0; i < len; i += 4) {
        uint32_t v = (uint32_t)src[i] | (uint32_t)src[i + 1] << 8 | (uint32_t)src[i + 2] << 16
                   | (uint32_t)src[i + 3] << 24;
        cset.words[slot][(offset + i) / 4] &= v;   /* programming only clears bits */
    }
    return 0;
}

const void *hal_cset_map(unsigned slot)
{
    return slot < HAL_CSET_SLOTS ? (const void *)cset.words[slot] : NULL;
}

void hal_cset_read(unsigned slot, uint32_t offset, void *data, uint32_t len)
{
    uint8_t *d = data;
    if (!in_slot(slot, offset, len)) {
        for (uint32_t i = 0; i < len; i++)
            d[i] = 0xFF;
        return;
    }
    const uint8_t *s = (const uint8_t *)cset.words[slot] + offset;
    for (uint32_t i = 0; i < len; i++)
        d[i] = s[i];
}
