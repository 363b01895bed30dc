/* boot_main.c - the stm32f405-feeder bootloader (flash sector 0; the
 * portable part is firmware/boot/core/boot_core.c).
 *
 * At reset: a JUMP request in the shared block starts its slot at once,
 * from reset state (boot_early), the IWDG started for it first (a system
 * reset stops the IWDG: without this an image that hangs before its own
 * hal_watchdog_start would hang for good, and one on trial would never be
 * rejected). Otherwise: the clock (HSE + PLL, as the
 * application), the pins (the board's: the bridge pins GPIO outputs held
 * low, CAN1 on PB8/PB9), TIM2 for hal_time_us, the IWDG at 5 s (a 128 KiB
 * sector erase stalls the CPU up to 2 s: RM0090 3.6, flash.c's bound 4 s;
 * the flash can not be read meanwhile, so nothing could feed it), bxCAN at
 * the stored configuration's node id and bit rate (boot_config.c), then
 * boot_main. The image's own hal_watchdog_start then sets the IWDG to its
 * timeout. The key images must be signed with is the key block at
 * __boot_key (boot_key_block.c); the minimum security counter's record is
 * sector 7 (counter_flash.c). The bootloader never
 * clears the reset flags (RCC_CSR) nor touches the application's RAM
 * below its own (the fault record): the application reads why it was
 * reset as if it had started directly. */
#include <stddef.h>
#include <stdint.h>

#include "boards/stm32f405-feeder/board_config.h"
#include "boards/stm32f4/boot_cm4.h"
#include "boards/stm32f4/counter_flash.h"
#include "firmware/boot/common/boot_key.h"
#include "firmware/boot/core/boot_config.h"
#include "firmware/boot/core/boot_core.h"
#include "firmware/boot/common/boot_shared.h"
#include "boards/stm32f4/clock.h"
#include "boards/stm32f4/core.h"
#include "boards/stm32f4/fault.h"
#include "boards/stm32f405-feeder/feeder.h"
#include "boards/stm32f4/flash.h"
#include "hal/hal_can.h"
#include "hal/hal_pwm.h"
#include "hal/hal_watchdog.h"
#include "boards/stm32f4/regs_rcc.h"
#include "boards/stm32f4/timebase.h"

#ifndef FW_VERSION
#define FW_VERSION "0.0.0-dev" /* the build's VERSION (boards/stm32f4/image.mk), as in firmware/app/protocol.c */
#endif

/* The linker scripts' (slots.ld, stm32f405xg-memory.ld). */
extern const uint8_t __image_slot_a[], __image_slot_b[], __image_slot_a_size[], __image_slot_b_size[];
extern const uint8_t __sram_start[];
extern const boot_key_block __boot_key;

enum { FLASH_BASE = 0x08000000u, WATCHDOG_MS = 5000 };

static const stm32f4_flash flash = {.regs = STM32F4_FLASH_REGS, .mem = FLASH_BASE};

static uint32_t slot_addr(unsigned slot)
{
    return (uint32_t)(uintptr_t)(slot == 0 ? __image_slot_a : __image_slot_b);
}

static uint32_t slot_size(unsigned slot)
{
    return (uint32_t)(uintptr_t)(slot == 0 ? __image_slot_a_size : __image_slot_b_size);
}

/* The slot's sector (slots.ld: sectors 5 and 6, one sector each). */
static int f_erase(void *ctx, unsigned slot)
{
    (void)ctx;
    uint32_t start, size;
    int n = stm32f4_flash_sector_of(slot_addr(slot) - FLASH_BASE, &start, &size);
    if (slot >= HAL_IMAGE_SLOTS || n < 0 || start != slot_addr(slot) - FLASH_BASE || size != slot_size(slot)) {
        return -1;
    }
    hal_watchdog_kick(); /* a whole period for the erase */
    int r = stm32f4_flash_erase_sector(&flash, (unsigned)n);
    hal_watchdog_kick();
    return r;
}

static int f_program(void *ctx, unsigned slot, uint32_t off, const void *data, uint32_t len)
{
    (void)ctx;
    if (slot >= HAL_IMAGE_SLOTS || off > slot_size(slot) || len > slot_size(slot) - off) {
        return -1;
    }
    return stm32f4_flash_program(&flash, slot_addr(slot) - FLASH_BASE + off, data, len);
}

static int f_read(void *ctx, unsigned slot, uint32_t off, void *data, uint32_t len)
{
    (void)ctx;
    if (slot >= HAL_IMAGE_SLOTS || off > slot_size(slot) || len > slot_size(slot) - off) {
        return -1;
    }
    const uint8_t *p = (const uint8_t *)(uintptr_t)slot_addr(slot) + off;
    uint8_t *d = data;
    for (uint32_t i = 0; i < len; i++) {
        d[i] = p[i];
    }
    return 0;
}

/* header_ok: boot_core.c sets its own, from this board's boot_board */
static const upd_flash slots = {.ctx = NULL, .erase = f_erase, .program = f_program, .read = f_read, .header_ok = NULL};

static void reset(void)
{
    stm32f4_reset_now();
}

/* Before an image starts (boot_early): the IWDG at the bootloader's own
 * timeout, long enough for the image's set-up before its own start. */
static void watchdog_for_image(void)
{
    if (hal_watchdog_start(WATCHDOG_MS) != 0) {
        /* runs on its previous (reset: the longest) timeout: still counts */
    }
}

/* The bootloader drives nothing: the bridge pins stay GPIO outputs held
 * low (pins.c), its timers are never started. */
void stm32f4_board_safe_outputs(void)
{
}

/* nvm.c's guard (hal_nvm.h: no flash writes with the outputs on): off. */
bool hal_pwm_enabled(void)
{
    return false;
}

static const stm32f4_clock_cfg clock_cfg = {
    .hse_hz = FEEDER_HSE_HZ,
    .pll_m = FEEDER_PLL_M,
    .pll_n = FEEDER_PLL_N,
    .pll_p = FEEDER_PLL_P,
    .pll_q = FEEDER_PLL_Q,
    .ahb_div = FEEDER_AHB_DIV,
    .apb1_div = FEEDER_APB1_DIV,
    .apb2_div = FEEDER_APB2_DIV,
};

int main(void)
{
    const boot_board b = {
        .board_id = HAL_IMAGE_BOARD_STM32F405_FEEDER,
        .board_name = FEEDER_BOARD_NAME,
        .version = FW_VERSION,
        .slot_addr = {slot_addr(0), slot_addr(1)},
        .slot_size = {slot_size(0), slot_size(1)},
        .writable = {true, true},
        .slot_mem = {__image_slot_a, __image_slot_b},
        .ram_start = (uint32_t)(uintptr_t)__sram_start,
        .ram_end = (uint32_t)(uintptr_t)&__boot_shared,
        .flash = &slots,
        .pub = boot_key_of(&__boot_key),
        .counter = stm32f4_counter_flash(),
        .kick = hal_watchdog_kick,
        .watchdog_start = watchdog_for_image,
        .idle = NULL, /* busy: no periodic interrupt to wake a WFI for the heartbeats */
        .reset = reset,
        .start = boot_cm4_start,
        .shared = &__boot_shared,
    };
    uint32_t vtor, sp, pc;
    if (boot_early(&b, &vtor, &sp, &pc) >= 0) {
        boot_cm4_start(vtor, sp, pc);
    }

    (void)stm32f4_clock_init(&clock_cfg, STM32F4_RCC, STM32F4_FLASH_REGS, STM32F4_PWR);
    const stm32f4_clocks *ck = stm32f4_clocks_get();
    if (hal_watchdog_start(WATCHDOG_MS) != 0) {
        /* runs on its previous (reset: the longest) timeout: still fed */
    }
    feeder_pins_init();
    stm32f4_timebase_init(ck->tim_apb1_hz);
    reg_set(&STM32F4_RCC->APB1ENR, RCC_APB1ENR_CAN1EN);
    (void)reg_rd(&STM32F4_RCC->APB1ENR);
    feeder_can_init();

    uint32_t node, bitrate;
    boot_config_can(&node, &bitrate);
    const hal_can_filter filters[2] = {{.match = (uint16_t)(node << 5), .mask = 0x7F0}, {.match = 0, .mask = 0x7F0}};
    if (hal_can_start(bitrate, filters, 2) != 0 && hal_can_start(BOOT_DEFAULT_BITRATE, filters, 2) != 0) {
        /* no bus: the decision still runs its image after the window */
    }
    boot_main(&b, node);
    stm32f4_reset_now();
}
