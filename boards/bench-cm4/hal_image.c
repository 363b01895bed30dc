/* hal_image.c - hal_image.h on the bench: no image slots (the benchmark
 * runs the tick from RAM under an emulator; nothing is ever updated). A
 * slot reads EMPTY, nothing is writable, no key, every write and the
 * reset are refused or ignored. */
#include <stdint.h>

#include "hal/hal_image.h"

uint32_t hal_image_board_id(void)
{
    return 0;
}
int hal_image_running_slot(void)
{
    return -1;
}
uint32_t hal_image_slot_size(unsigned slot)
{
    (void)slot;
    return 0;
}
int hal_image_slot_writable(unsigned slot)
{
    (void)slot;
    return 0;
}

void hal_image_slot_get(unsigned slot, hal_image_slot_info *info)
{
    (void)slot;
    *info = (hal_image_slot_info){.state = HAL_IMAGE_EMPTY};
}

int hal_image_header_ok(unsigned slot, const uint8_t bytes[HAL_IMAGE_FIELD_BYTES])
{
    (void)slot;
    (void)bytes;
    return 0;
}

const uint8_t *hal_image_boot_key(void)
{
    return 0; /* no bootloader, no key: every update refused */
}

uint32_t hal_image_min_counter(void)
{
    return 0;
}

int hal_image_raise_counter(uint32_t value)
{
    (void)value;
    return -1;
}

int hal_image_update_target(void)
{
    return -1;
}
int hal_image_erase(unsigned slot)
{
    (void)slot;
    return -1;
}

int hal_image_program(unsigned slot, uint32_t offset, const void *data, uint32_t len)
{
    (void)slot;
    (void)offset;
    (void)data;
    (void)len;
    return -1;
}

int hal_image_set_word(unsigned slot, uint32_t offset, uint32_t value)
{
    (void)slot;
    (void)offset;
    (void)value;
    return -1;
}

int hal_image_read(unsigned slot, uint32_t offset, void *buf, uint32_t len)
{
    (void)slot;
    (void)offset;
    (void)buf;
    (void)len;
    return -1;
}

void hal_image_reset(hal_boot_request req)
{
    (void)req;
}
