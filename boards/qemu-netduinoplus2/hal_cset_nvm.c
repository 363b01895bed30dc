/* hal_cset_nvm.c - hal_cset_nvm.h on two RAM slots with flash semantics,
 * as hal_nvm.c does for the configuration (QEMU does not model the flash
 * interface): erase sets a slot to 0xFF, programming only clears bits.
 * At a fixed address (__qemu_cset, slots.ld: emulated flash, outside the
 * firmware's RAM, never zeroed by a start-up), so a stored coefficient set
 * survives hal_system_reset() but not a restart of QEMU (the bootloader's
 * cold start, or the first boot without it, finds no magic and erases
 * both).
 * Refused while the outputs are enabled, as on the real board. */
#include <stddef.h>
#include <stdint.h>

#include "hal/hal_cset_nvm.h"
#include "hal/hal_pwm.h"
#include "boards/qemu-netduinoplus2/qemu_board.h"
#include "boards/qemu-netduinoplus2/ram_flash.h"

enum { SLOT_BYTES = 10752 };   /* a record: 64 + the 10476-byte image + 8 + 128 = 10676 (coeff_store.h) */
#define CSET_MAGIC 0x43534551u /* "QESC" */

typedef struct {
    uint32_t words[HAL_CSET_SLOTS][SLOT_BYTES / 4];
    uint32_t magic;
} ram_slots;

extern ram_slots __qemu_cset; /* slots.ld */
#define cset __qemu_cset

_Static_assert(sizeof(ram_slots) <= 24u * 1024u, "slots.ld's __qemu_cset_size");

void qemu_cset_init(void)
{
    if (cset.magic == CSET_MAGIC) {
        return;
    }
    for (unsigned s = 0; s < HAL_CSET_SLOTS; s++) {
        ram_flash_erase(cset.words[s], SLOT_BYTES);
    }
    cset.magic = CSET_MAGIC;
}

uint32_t hal_cset_slot_size(void)
{
    return SLOT_BYTES;
}

int hal_cset_erase(unsigned slot)
{
    if (slot >= HAL_CSET_SLOTS || hal_pwm_enabled()) {
        return -1;
    }
    ram_flash_erase(cset.words[slot], SLOT_BYTES);
    return 0;
}

int hal_cset_program(unsigned slot, uint32_t offset, const void *data, uint32_t len)
{
    if (slot >= HAL_CSET_SLOTS || hal_pwm_enabled()) {
        return -1;
    }
    return ram_flash_program(cset.words[slot], SLOT_BYTES, offset, data, len);
}

const void *hal_cset_map(unsigned slot)
{
    return slot < HAL_CSET_SLOTS ? (const void *)cset.words[slot] : NULL;
}

void hal_cset_read(unsigned slot, uint32_t offset, void *data, uint32_t len)
{
    /* outside a slot reads as erased */
    (void)ram_flash_read(slot < HAL_CSET_SLOTS ? cset.words[slot] : cset.words[0],
                         slot < HAL_CSET_SLOTS ? SLOT_BYTES : 0, offset, data, len);
}
