/* hal_image.c - hal_image.h on the STM32F405's flash: slot A = sector 5
 * (0x08020000), slot B = sector 6 (0x08040000), 128 KiB each; a slot's
 * state by the bootloader's own rules (firmware/boot/common/image.h, on the mapped
 * bytes); erase and program through flash.c.
 *
 * The erase of a 128 KiB sector takes up to 2 s (datasheet, x32), and
 * every fetch from flash stalls meanwhile: no interrupt, no main loop, no
 * kick of the IWDG, whose timeout is 1.5 s (APP_WATCHDOG_MS at the fastest
 * LSI). The watchdog's timeout is therefore raised to ERASE_WDG_MS for the
 * erase and set back after it (stm32f4_watchdog_stretch), rather than
 * running a RAM-resident erase loop: the stall also stops the tick, whose
 * outputs are off (hal_image_erase refuses otherwise), and a hang of the
 * erase itself is still caught, later. The tick does not see the main
 * loop stall either: it does not run.
 *
 * The image runs from the slot it is linked for (__image_slot, the
 * boot build's linker symbol; weak: an image linked the old way runs from
 * sector 5 on, i.e. slot A's space, which is then the running slot too).
 * That slot is never erased or programmed, whatever anyone asks.
 *
 * The key images must be signed with is the bootloader's (its key block
 * at __boot_key, the last 64 bytes of sector 0); the minimum security
 * counter is its record in sector 7 (counter_flash.c), never erased here. */
#include <stddef.h>
#include <stdint.h>

#include "firmware/boot/common/boot_key.h"
#include "firmware/boot/common/boot_shared.h"
#include "firmware/base/bytes.h"
#include "firmware/boot/common/image.h"
#include "boards/stm32f4/counter_flash.h"
#include "boards/stm32f4/flash.h"
#include "hal/hal_board.h"
#include "hal/hal_image.h"
#include "hal/hal_pwm.h"
#include "boards/stm32f4/iwdg.h"
#include "boards/stm32f4/regs_flash.h"

enum {
    SLOT_BYTES = 128 * 1024,
    SLOT_A_SECTOR = 5,
    /* beyond the datasheet's 2 s for a 128 KiB erase; flash.c's BSY wait
     * (8 s) is never reached: the CPU stalls fetching from the bank being
     * erased, so the watchdog cuts an erase that never ends first */
    ERASE_WDG_MS = 6000,
};
#define SLOT_A_ADDR 0x08020000u
#define SLOT_B_ADDR 0x08040000u

extern const char __image_slot[];
extern const boot_key_block __boot_key;
/* Weak until every image is linked for a slot (the boot build's linker
 * scripts): without them, slot A's space holds this code, and no shared
 * block exists to leave a request in. */
#pragma weak __image_slot
#pragma weak __boot_shared

static const stm32f4_flash flash = {
    .regs = STM32F4_FLASH_REGS,
    .mem = STM32F4_FLASH_MEM_BASE,
};

static uint32_t addr_of(unsigned slot)
{
    return slot == 0 ? SLOT_A_ADDR : SLOT_B_ADDR;
}

uint32_t hal_image_board_id(void)
{
    return HAL_IMAGE_BOARD_STM32F405_FEEDER;
}

int hal_image_running_slot(void)
{
    return (uintptr_t)__image_slot == 1u ? 1 : 0;
}

uint32_t hal_image_slot_size(unsigned slot)
{
    return slot < HAL_IMAGE_SLOTS ? SLOT_BYTES : 0;
}
int hal_image_slot_writable(unsigned slot)
{
    return slot < HAL_IMAGE_SLOTS;
}

const uint8_t *hal_image_boot_key(void)
{
    return boot_key_of(&__boot_key);
}

uint32_t hal_image_min_counter(void)
{
    return sec_counter_get(stm32f4_counter_flash());
}

int hal_image_raise_counter(uint32_t value)
{
    if (hal_pwm_enabled()) {
        return -1;
    }
    return sec_counter_raise(stm32f4_counter_flash(), value);
}

void hal_image_slot_get(unsigned slot, hal_image_slot_info *info)
{
    unsigned s = slot < HAL_IMAGE_SLOTS ? slot : 0;
    boot_image_inspect((const uint8_t *)(uintptr_t)addr_of(s), SLOT_BYTES, s, HAL_IMAGE_BOARD_STM32F405_FEEDER,
                       addr_of(s), hal_image_min_counter(), info);
}

int hal_image_header_ok(unsigned slot, const uint8_t bytes[HAL_IMAGE_FIELD_BYTES])
{
    if (slot >= HAL_IMAGE_SLOTS) {
        return 0;
    }
    return boot_header_ok(bytes, HAL_IMAGE_BOARD_STM32F405_FEEDER, slot, addr_of(slot), SLOT_BYTES);
}

int hal_image_update_target(void)
{
    hal_image_slot_info info[HAL_IMAGE_SLOTS];
    hal_image_slot_get(0, &info[0]);
    hal_image_slot_get(1, &info[1]);
    const bool writable[HAL_IMAGE_SLOTS] = {true, true};
    return boot_update_target(info, hal_image_running_slot(), writable);
}

/* Never the slot this code runs from; never with the outputs on. */
static bool may_write(unsigned slot)
{
    return slot < HAL_IMAGE_SLOTS && (int)slot != hal_image_running_slot() && !hal_pwm_enabled();
}

int hal_image_erase(unsigned slot)
{
    if (!may_write(slot)) {
        return -1;
    }
    (void)stm32f4_watchdog_stretch(ERASE_WDG_MS);
    int r = stm32f4_flash_erase_sector(&flash, SLOT_A_SECTOR + slot);
    (void)stm32f4_watchdog_stretch(0);
    return r;
}

int hal_image_program(unsigned slot, uint32_t offset, const void *data, uint32_t len)
{
    if (!may_write(slot) || ((offset | len) & 3u) || offset > SLOT_BYTES || len > SLOT_BYTES - offset) {
        return -1;
    }
    return stm32f4_flash_program(&flash, addr_of(slot) - STM32F4_FLASH_MEM_BASE + offset, data, len);
}

int hal_image_set_word(unsigned slot, uint32_t offset, uint32_t value)
{
    /* the running slot's confirm and reject too: one word, ~100 us of stall */
    if (slot >= HAL_IMAGE_SLOTS || hal_pwm_enabled() || offset < HAL_IMAGE_OFF_COMMIT ||
        offset > HAL_IMAGE_OFF_REJECT || (offset & 3u)) {
        return -1;
    }
    const uint8_t *w = (const uint8_t *)(uintptr_t)(addr_of(slot) + offset);
    if (le_get32(w) != HAL_IMAGE_ERASED) {
        return -1;
    }
    const uint8_t b[4] = {(uint8_t)value, (uint8_t)(value >> 8), (uint8_t)(value >> 16), (uint8_t)(value >> 24)};
    return stm32f4_flash_program(&flash, addr_of(slot) - STM32F4_FLASH_MEM_BASE + offset, b, 4);
}

int hal_image_read(unsigned slot, uint32_t offset, void *buf, uint32_t len)
{
    if (slot >= HAL_IMAGE_SLOTS || offset > SLOT_BYTES || len > SLOT_BYTES - offset) {
        return -1;
    }
    const uint8_t *src = (const uint8_t *)(uintptr_t)(addr_of(slot) + offset);
    uint8_t *d = buf;
    for (uint32_t i = 0; i < len; i++) {
        d[i] = src[i];
    }
    return 0;
}

void hal_image_reset(hal_boot_request req)
{
    hal_pwm_enable(false);
    if (&__boot_shared != NULL) {
        boot_shared_put(&__boot_shared, (uint32_t)req, BOOT_SHARED_NONE);
    }
    hal_system_reset();
}
