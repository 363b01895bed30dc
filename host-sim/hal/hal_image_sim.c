/* hal_image_sim.c - hal_image.h on host-sim: two RAM slots with flash
 * semantics (an erase sets every byte to 0xFF, a program only clears bits,
 * g_hw.nvm_budget cuts both short as a power loss), the slot's state by
 * the bootloader's own rules (firmware/boot/common/image.h), the minimum
 * security counter's record in RAM with the same semantics and budget
 * (firmware/boot/common/sec_counter.h), the board's key (the build's:
 * boot_key_gen.h, host-sim/mkimage/mkimage.mk), and hal_image_reset
 * recorded for sim.c, which models the boot (sim_image_boot: the
 * bootloader's decision, signature check included) and starts the firmware
 * again. Nothing runs from the slots: the firmware on host-sim is always
 * this binary, whatever a slot holds. */
#include <string.h>

#include "firmware/base/bytes.h"
#include "firmware/boot/common/image.h"
#include "firmware/boot/common/image_sig.h"
#include "firmware/boot/common/sec_counter.h"
#include "host-sim/hal/sim_hw.h"

#include "boot_key_gen.h" /* generated: $(HOST)/key/ */

static uint32_t addr_of(unsigned slot)
{
    return slot == 0 ? SIM_IMAGE_ADDR_A : SIM_IMAGE_ADDR_B;
}

uint32_t hal_image_board_id(void)
{
    return HAL_IMAGE_BOARD_HOST_SIM;
}

void sim_image_default_key(void)
{
    static const uint8_t key[HAL_IMAGE_PUBLIC_KEY_BYTES] = BOOT_KEY_PUB_INIT;
    memcpy(g_hw.boot_key, key, sizeof key);
    g_hw.boot_key_none = false;
}

const uint8_t *hal_image_boot_key(void)
{
    return g_hw.boot_key_none ? NULL : g_hw.boot_key;
}

/* ---- the security counter's record ---- */
static int c_read(void *ctx, uint32_t off, uint32_t *word)
{
    (void)ctx;
    if (off > SIM_SEC_COUNTER_BYTES - 4u) {
        return -1;
    }
    memcpy(word, &g_hw.sec_counter[off], 4); /* host byte order = the board's (little-endian) */
    return 0;
}

static int c_program(void *ctx, uint32_t off, uint32_t word)
{
    (void)ctx;
    if (off > SIM_SEC_COUNTER_BYTES - 4u || !sim_hw_spend()) {
        return -1; /* cut: the word as it was */
    }
    g_hw.nvm_writes++;
    uint32_t v;
    memcpy(&v, &g_hw.sec_counter[off], 4);
    v &= word; /* only clears bits */
    memcpy(&g_hw.sec_counter[off], &v, 4);
    return v == word ? 0 : -1;
}

static const sec_counter_flash counter_flash = {
    .ctx = NULL, .bytes = SIM_SEC_COUNTER_BYTES, .read = c_read, .program = c_program};

uint32_t hal_image_min_counter(void)
{
    return sec_counter_get(&counter_flash);
}

int hal_image_raise_counter(uint32_t value)
{
    if (g_hw.enabled) {
        return -1;
    }
    return sec_counter_raise(&counter_flash, value);
}
int hal_image_running_slot(void)
{
    return g_hw.image_running;
}
uint32_t hal_image_slot_size(unsigned slot)
{
    return slot < HAL_IMAGE_SLOTS ? SIM_IMAGE_SLOT_BYTES : 0;
}
int hal_image_slot_writable(unsigned slot)
{
    return slot < HAL_IMAGE_SLOTS;
}

void hal_image_slot_get(unsigned slot, hal_image_slot_info *info)
{
    if (slot >= HAL_IMAGE_SLOTS) {
        memset(info, 0, sizeof *info);
        info->state = HAL_IMAGE_EMPTY;
        return;
    }
    boot_image_inspect(g_hw.image[slot], SIM_IMAGE_SLOT_BYTES, slot, HAL_IMAGE_BOARD_HOST_SIM, addr_of(slot),
                       hal_image_min_counter(), info);
}

int hal_image_header_ok(unsigned slot, const uint8_t bytes[HAL_IMAGE_FIELD_BYTES])
{
    if (slot >= HAL_IMAGE_SLOTS) {
        return 0;
    }
    return boot_header_ok(bytes, HAL_IMAGE_BOARD_HOST_SIM, slot, addr_of(slot), SIM_IMAGE_SLOT_BYTES);
}

static void infos(hal_image_slot_info info[HAL_IMAGE_SLOTS])
{
    for (unsigned s = 0; s < HAL_IMAGE_SLOTS; s++) {
        hal_image_slot_get(s, &info[s]);
    }
}

int hal_image_update_target(void)
{
    hal_image_slot_info info[HAL_IMAGE_SLOTS];
    infos(info);
    const bool writable[HAL_IMAGE_SLOTS] = {true, true};
    return boot_update_target(info, g_hw.image_running, writable);
}

/* The firmware's own slot and a slot under running outputs are never written. */
static bool may_write(unsigned slot)
{
    return slot < HAL_IMAGE_SLOTS && (int)slot != g_hw.image_running && !g_hw.enabled;
}

int hal_image_erase(unsigned slot)
{
    if (!may_write(slot)) {
        return -1;
    }
    g_hw.nvm_erases++;
    for (uint32_t w = 0; w < SIM_IMAGE_SLOT_BYTES / 4; w++) {
        if (!sim_hw_spend()) {
            return -1; /* cut short: a prefix erased, the rest as it was */
        }
        memset(&g_hw.image[slot][(size_t)w * 4u], 0xFF, 4);
    }
    return 0;
}

static int program(unsigned slot, uint32_t offset, const uint8_t *src, uint32_t len)
{
    for (uint32_t i = 0; i < len; i += 4) {
        if (!sim_hw_spend()) {
            return -1;
        }
        g_hw.nvm_writes++;
        uint8_t *cell = &g_hw.image[slot][offset + i];
        for (unsigned k = 0; k < 4; k++) {
            cell[k] &= src[i + k]; /* only clears bits */
        }
        if (memcmp(cell, src + i, 4) != 0) {
            return -1; /* as the board's read-back: the cell was not erased */
        }
    }
    return 0;
}

int hal_image_program(unsigned slot, uint32_t offset, const void *data, uint32_t len)
{
    if (!may_write(slot) || offset % 4 || len % 4 || offset > SIM_IMAGE_SLOT_BYTES ||
        len > SIM_IMAGE_SLOT_BYTES - offset) {
        return -1;
    }
    return program(slot, offset, data, len);
}

int hal_image_set_word(unsigned slot, uint32_t offset, uint32_t value)
{
    if (slot >= HAL_IMAGE_SLOTS || g_hw.enabled || offset < HAL_IMAGE_OFF_COMMIT || offset > HAL_IMAGE_OFF_REJECT ||
        offset % 4) {
        return -1;
    }
    if (le_get32(&g_hw.image[slot][offset]) != HAL_IMAGE_ERASED) {
        return -1;
    }
    const uint8_t b[4] = {(uint8_t)value, (uint8_t)(value >> 8), (uint8_t)(value >> 16), (uint8_t)(value >> 24)};
    return program(slot, offset, b, 4);
}

int hal_image_read(unsigned slot, uint32_t offset, void *buf, uint32_t len)
{
    if (slot >= HAL_IMAGE_SLOTS || offset > SIM_IMAGE_SLOT_BYTES || len > SIM_IMAGE_SLOT_BYTES - offset) {
        return -1;
    }
    memcpy(buf, &g_hw.image[slot][offset], len);
    return 0;
}

void hal_image_reset(hal_boot_request req)
{
    g_hw.image_resets++;
    g_hw.image_reset_pending = true;
    g_hw.image_reset_req = req;
    g_hw.enabled = false; /* the chip resets: every output off */
}

static void set_word_boot(unsigned slot, uint32_t offset, uint32_t value)
{
    if (le_get32(&g_hw.image[slot][offset]) != HAL_IMAGE_ERASED) {
        return;
    }
    const uint8_t b[4] = {(uint8_t)value, (uint8_t)(value >> 8), (uint8_t)(value >> 16), (uint8_t)(value >> 24)};
    (void)program(slot, offset, b, 4);
}

int sim_image_boot(bool stay)
{
    hal_image_slot_info info[HAL_IMAGE_SLOTS];
    /* one reject per round: the ON_TRIAL ones, then one per failed signature */
    for (unsigned round = 0; round < 2u * HAL_IMAGE_SLOTS + 1u; round++) {
        infos(info);
        uint32_t min = hal_image_min_counter();
        uint32_t floor = boot_counter_floor(info, min);
        if (floor > min && sec_counter_raise(&counter_flash, floor) == 0) {
            infos(info); /* a slot below the raised minimum: REJECTED */
        }
        boot_plan p = boot_decide(info, stay);
        if (p.reject_slot >= 0) {
            set_word_boot((unsigned)p.reject_slot, HAL_IMAGE_OFF_REJECT, HAL_IMAGE_REJECT);
            continue;
        }
        if (p.run_slot >= 0 &&
            !image_signature_ok_mem(g_hw.image[p.run_slot], info[p.run_slot].header.length, hal_image_boot_key())) {
            set_word_boot((unsigned)p.run_slot, HAL_IMAGE_OFF_REJECT, HAL_IMAGE_REJECT);
            continue;
        }
        if (p.trial_slot >= 0) {
            set_word_boot((unsigned)p.trial_slot, HAL_IMAGE_OFF_TRIAL, HAL_IMAGE_TRIAL);
        }
        g_hw.image_running = p.run_slot;
        return p.run_slot;
    }
    g_hw.image_running = -1;
    return -1;
}
