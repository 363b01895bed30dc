/* hal_nvm.c - hal_nvm.h on two RAM slots with flash semantics.
 *
 * QEMU loads the image's flash as ROM and does not model the flash
 * interface (FLASH_KEYR, _CR, _SR read 0 and ignore writes; a programmed
 * word stays as it was: checked), so the configuration slots are RAM: an
 * erase sets a slot to 0xFF, programming only clears bits, reads copy.
 * They sit in .noinit, which the start-up code leaves alone and QEMU keeps
 * across a system reset, so a saved configuration survives
 * hal_system_reset() (as flash would) but not a restart of QEMU (QEMU's
 * RAM starts zeroed; the first boot finds no magic word and erases both
 * slots, like new flash). Erase and program are refused while the outputs
 * are enabled, as on the real board (boards/stm32f4-common/nvm.c). */
#include <stdint.h>

#include "hal_nvm.h"
#include "hal_pwm.h"
#include "qemu_board.h"

enum { SLOT_BYTES = 1024 };              /* the store needs 4 * (64 + 4) at most */
#define NVM_MAGIC 0x4E564D51u            /* "QMVN" */

typedef struct {
    uint32_t magic;
    uint32_t words[HAL_NVM_SLOTS][SLOT_BYTES / 4];
} ram_slots;

__attribute__((section(".noinit"))) static ram_slots nvm;

void qemu_nvm_init(void)
{
    if (nvm.magic == NVM_MAGIC)
        return;
    for (unsigned s = 0; s < HAL_NVM_SLOTS; s++)
        for (unsigned w = 0; w < SLOT_BYTES / 4; w++)
            nvm.words[s][w] = 0xFFFFFFFFu;
    nvm.magic = NVM_MAGIC;
}

uint32_t hal_nvm_slot_size(void)
{
    return SLOT_BYTES;
}

static bool in_slot(unsigned slot, uint32_t offset, uint32_t len)
{
    return slot < HAL_NVM_SLOTS && offset <= SLOT_BYTES && len <= SLOT_BYTES - offset;
}

int hal_nvm_erase(unsigned slot)
{
    if (slot >= HAL_NVM_SLOTS || hal_pwm_enabled())
        return -1;
    for (unsigned w = 0; w < SLOT_BYTES / 4; w++)
        nvm.words[slot][w] = 0xFFFFFFFFu;
    return 0;
}

int hal_nvm_program(unsigned slot, uint32_t offset, const void *data, uint32_t len)
{
    if (!in_slot(slot, offset, len) || ((offset | len) & 3u) || hal_pwm_enabled())
        return -1;
    const uint8_t *src = data;
    for (uint32_t i = 0; i < len; i += 4) {
        uint32_t v = (uint32_t)src[i] | (uint32_t)src[i + 1] << 8 | (uint32_t)src[i + 2] << 16
                   | (uint32_t)src[i + 3] << 24;
        nvm.words[slot][(offset + i) / 4] &= v;   /* programming only clears bits */
    }
    return 0;
}

void hal_nvm_read(unsigned slot, uint32_t offset, void *data, uint32_t len)
{
    uint8_t *d = data;
    if (!in_slot(slot, offset, len)) {
        for (uint32_t i = 0; i < len; i++)
            d[i] = 0xFF;
        return;
    }
    const uint8_t *s = (const uint8_t *)nvm.words[slot] + offset;
    for (uint32_t i = 0; i < len; i++)
        d[i] = s[i];
}
