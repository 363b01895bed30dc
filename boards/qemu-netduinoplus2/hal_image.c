/* hal_image.c - hal_image.h on QEMU's netduinoplus2: slot A is SRAM at
 * 0x20020000, slot B SRAM at 0x20004000 (64 KiB each, outside the
 * application's RAM region and kept across QEMU's system reset: slots.ld),
 * written here with flash semantics (ram_flash.c): an erase sets a slot to
 * 0xFF, a program only clears bits and is read back. So updates follow each
 * other A to B to A as on the real board. A slot's state by the
 * bootloader's own rules (firmware/boot/common/image.h), with the minimum
 * security counter of its record (counter_ram.c); the key images must be
 * signed with is the bootloader's key block (__boot_key, the last 64 bytes
 * of flash sector 0). Refused while the outputs are enabled, as on the
 * real board. */
#include <stddef.h>
#include <stdint.h>

#include "firmware/boot/common/boot_key.h"
#include "firmware/boot/common/boot_shared.h"
#include "firmware/boot/common/image.h"
#include "hal/hal_board.h"
#include "hal/hal_image.h"
#include "hal/hal_pwm.h"
#include "boards/qemu-netduinoplus2/counter_ram.h"
#include "boards/qemu-netduinoplus2/ram_flash.h"

enum { SLOT_BYTES = 64 * 1024 };
#define SLOT_A_ADDR 0x20020000u
#define SLOT_B_ADDR 0x20004000u

extern const char __image_slot[];
extern const boot_key_block __boot_key;
/* Weak until every image is linked for a slot (the boot build's linker
 * scripts): without them the image runs from slot A. */
#pragma weak __image_slot
#pragma weak __boot_shared

static uint32_t addr_of(unsigned slot)
{
    return slot == 0 ? SLOT_A_ADDR : SLOT_B_ADDR;
}

static volatile uint32_t *words_of(unsigned slot)
{
    return (volatile uint32_t *)(uintptr_t)addr_of(slot);
}

uint32_t hal_image_board_id(void)
{
    return HAL_IMAGE_BOARD_QEMU_NETDUINOPLUS2;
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
    return sec_counter_get(qemu_counter_flash());
}

int hal_image_raise_counter(uint32_t value)
{
    if (hal_pwm_enabled()) {
        return -1;
    }
    return sec_counter_raise(qemu_counter_flash(), value);
}

void hal_image_slot_get(unsigned slot, hal_image_slot_info *info)
{
    unsigned s = slot < HAL_IMAGE_SLOTS ? slot : 0;
    boot_image_inspect((const uint8_t *)(uintptr_t)addr_of(s), SLOT_BYTES, s, HAL_IMAGE_BOARD_QEMU_NETDUINOPLUS2,
                       addr_of(s), hal_image_min_counter(), info);
}

int hal_image_header_ok(unsigned slot, const uint8_t bytes[HAL_IMAGE_FIELD_BYTES])
{
    if (slot >= HAL_IMAGE_SLOTS) {
        return 0;
    }
    return boot_header_ok(bytes, HAL_IMAGE_BOARD_QEMU_NETDUINOPLUS2, slot, addr_of(slot), SLOT_BYTES);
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
    ram_flash_erase(words_of(slot), SLOT_BYTES);
    return 0;
}

int hal_image_program(unsigned slot, uint32_t offset, const void *data, uint32_t len)
{
    if (!may_write(slot)) {
        return -1;
    }
    return ram_flash_program(words_of(slot), SLOT_BYTES, offset, data, len);
}

int hal_image_set_word(unsigned slot, uint32_t offset, uint32_t value)
{
    /* the running one's too (confirm, reject): one word */
    if (slot >= HAL_IMAGE_SLOTS || hal_pwm_enabled() || offset < HAL_IMAGE_OFF_COMMIT ||
        offset > HAL_IMAGE_OFF_REJECT || (offset & 3u) || words_of(slot)[offset / 4u] != HAL_IMAGE_ERASED) {
        return -1;
    }
    const uint8_t b[4] = {(uint8_t)value, (uint8_t)(value >> 8), (uint8_t)(value >> 16), (uint8_t)(value >> 24)};
    return ram_flash_program(words_of(slot), SLOT_BYTES, offset, b, 4);
}

int hal_image_read(unsigned slot, uint32_t offset, void *buf, uint32_t len)
{
    if (slot >= HAL_IMAGE_SLOTS) {
        return -1;
    }
    return ram_flash_read(words_of(slot), SLOT_BYTES, offset, buf, len);
}

void hal_image_reset(hal_boot_request req)
{
    hal_pwm_enable(false);
    if (&__boot_shared != NULL) {
        boot_shared_put(&__boot_shared, (uint32_t)req, BOOT_SHARED_NONE);
    }
    hal_system_reset();
}
