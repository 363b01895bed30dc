/* hal_nvm.c - hal_nvm.h on two RAM slots with flash semantics.
 *
 * QEMU loads the image's flash as ROM and does not model the flash
 * interface (FLASH_KEYR, _CR, _SR read 0 and ignore writes; a programmed
 * word stays as it was: checked), so the configuration slots are RAM: an
 * erase sets a slot to 0xFF, programming only clears bits, reads copy.
 * They sit at a fixed address (__qemu_nvm, slots.ld) that the application
 * and the bootloader share (the bootloader reads the node id and bit rate
 * there, as on the real board), which no start-up code touches and QEMU
 * keeps across a system reset, so a saved configuration survives
 * hal_system_reset() (as flash would) but not a restart of QEMU (QEMU's
 * RAM starts zeroed; the bootloader's cold start, or the first boot
 * without it, finds no magic word and erases both slots, like new flash). Erase and program are refused while the outputs
 * are enabled, as on the real board (boards/stm32f4/nvm.c); the
 * flash semantics are ram_flash.c's. */
#include <stdint.h>

#include "hal/hal_nvm.h"
#include "hal/hal_pwm.h"
#include "boards/qemu-netduinoplus2/qemu_board.h"
#include "boards/qemu-netduinoplus2/ram_flash.h"

enum { SLOT_BYTES = 1024 };   /* the store needs 4 * (64 + 4) at most */
#define NVM_MAGIC 0x4E564D51u /* "QMVN" */

typedef struct {
    uint32_t magic;
    uint32_t words[HAL_NVM_SLOTS][SLOT_BYTES / 4];
} ram_slots;

extern ram_slots __qemu_nvm; /* slots.ld */
#define nvm __qemu_nvm

_Static_assert(sizeof(ram_slots) <= 4096, "slots.ld's __qemu_nvm_size");

void qemu_nvm_init(void)
{
    if (nvm.magic == NVM_MAGIC) {
        return;
    }
    for (unsigned s = 0; s < HAL_NVM_SLOTS; s++) {
        ram_flash_erase(nvm.words[s], SLOT_BYTES);
    }
    nvm.magic = NVM_MAGIC;
}

uint32_t hal_nvm_slot_size(void)
{
    return SLOT_BYTES;
}

int hal_nvm_erase(unsigned slot)
{
    if (slot >= HAL_NVM_SLOTS || hal_pwm_enabled()) {
        return -1;
    }
    ram_flash_erase(nvm.words[slot], SLOT_BYTES);
    return 0;
}

int hal_nvm_program(unsigned slot, uint32_t offset, const void *data, uint32_t len)
{
    if (slot >= HAL_NVM_SLOTS || hal_pwm_enabled()) {
        return -1;
    }
    return ram_flash_program(nvm.words[slot], SLOT_BYTES, offset, data, len);
}

void hal_nvm_read(unsigned slot, uint32_t offset, void *data, uint32_t len)
{
    /* outside a slot reads as erased */
    (void)ram_flash_read(slot < HAL_NVM_SLOTS ? nvm.words[slot] : nvm.words[0], slot < HAL_NVM_SLOTS ? SLOT_BYTES : 0,
                         offset, data, len);
}
