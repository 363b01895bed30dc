/* boot_main.c - the qemu-netduinoplus2 bootloader (flash sector 0; the
 * portable part is firmware/boot/core/boot_core.c).
 *
 * As on the real board (boards/stm32f405-feeder/boot/boot_main.c), with
 * QEMU's differences: no clock set-up (QEMU has no RCC model), the CAN is
 * the SLCAN adapter on USART1 (hal_can.c, slcan_dev.c: the application's),
 * no watchdog of its own while it runs (QEMU does not model the IWDG: the
 * emulated one, qemu_iwdg, is stopped at every reset as a system reset
 * stops the IWDG, and started before an image starts, which counts it from
 * its hal_board_init on), and every region that is flash on the real board
 * is RAM with flash semantics (erase = 0xFF, programming only clears bits:
 * ram_flash.c; slots.ld's map): both slots, the configuration slots (so it
 * listens at the stored node id and bit rate, boot_config.c, as the real
 * board), the coefficient-set slots, the security counter's record. QEMU
 * starts with SRAM zeroed: on a cold start (no shared block yet) every one
 * of them is erased, as new flash would be, and the factory image that
 * `make qemu` loads into the ROM staging area (0x08020000) is copied into
 * slot A: the factory's first flash. An image starts directly, not through
 * a reset (the reset would move TIM2's origin: boot_core.h, quiesce). */
#include <stddef.h>
#include <stdint.h>

#include "boards/stm32f4/boot_cm4.h"
#include "firmware/boot/core/boot_config.h"
#include "firmware/boot/core/boot_core.h"
#include "firmware/boot/common/boot_key.h"
#include "firmware/boot/common/boot_shared.h"
#include "boards/stm32f4/core.h"
#include "boards/stm32f4/fault.h"
#include "hal/hal_can.h"
#include "hal/hal_pwm.h"
#include "boards/stm32f4/nvic.h"
#include "boards/qemu-netduinoplus2/counter_ram.h"
#include "boards/qemu-netduinoplus2/ram_flash.h"
#include "boards/qemu-netduinoplus2/qemu_board.h"
#include "boards/stm32f4/regs_core.h"

#ifndef FW_VERSION
#define FW_VERSION "0.0.0-dev" /* the build's VERSION (boards/stm32f4/image.mk), as in firmware/app/protocol.c */
#endif

/* slots.ld's */
extern uint8_t __image_slot_a[], __image_slot_b[];
extern const uint8_t __image_slot_a_size[], __image_slot_b_size[];
extern const uint8_t __factory_staging[], __factory_staging_size[];
extern const uint8_t __sram_start[];
extern const boot_key_block __boot_key;

enum { IMAGE_WATCHDOG_MS = 5000 }; /* as the real board's bootloader: the image's set-up */

static uint8_t *slot_mem(unsigned slot)
{
    return slot == 0 ? __image_slot_a : __image_slot_b;
}

static uint32_t slot_size(unsigned slot)
{
    return (uint32_t)(uintptr_t)(slot == 0 ? __image_slot_a_size : __image_slot_b_size);
}

static volatile uint32_t *slot_words(unsigned slot)
{
    return (volatile uint32_t *)(void *)slot_mem(slot);
}

static int f_erase(void *ctx, unsigned slot)
{
    (void)ctx;
    if (slot >= HAL_IMAGE_SLOTS) {
        return -1;
    }
    ram_flash_erase(slot_words(slot), slot_size(slot));
    return 0;
}

static int f_program(void *ctx, unsigned slot, uint32_t off, const void *data, uint32_t len)
{
    (void)ctx;
    if (slot >= HAL_IMAGE_SLOTS) {
        return -1;
    }
    return ram_flash_program(slot_words(slot), slot_size(slot), off, data, len);
}

static int f_read(void *ctx, unsigned slot, uint32_t off, void *data, uint32_t len)
{
    (void)ctx;
    if (slot >= HAL_IMAGE_SLOTS) {
        return -1;
    }
    return ram_flash_read(slot_words(slot), slot_size(slot), off, data, len);
}

/* header_ok: boot_core.c sets its own, from this board's boot_board */
static const upd_flash slots = {.ctx = NULL, .erase = f_erase, .program = f_program, .read = f_read, .header_ok = NULL};

/* The cold start: every emulated flash region erased, as a new chip's;
 * then the factory image from the staging ROM into slot A (its header's
 * length, at most the slot), as the factory programs it. */
static void cold_start(void)
{
    for (unsigned s = 0; s < HAL_IMAGE_SLOTS; s++) {
        (void)f_erase(NULL, s);
    }
    qemu_nvm_init();  /* no magic yet: both configuration slots erased */
    qemu_cset_init(); /* the same for the coefficient sets */
    qemu_counter_erase();
    const uint8_t *f = __factory_staging;
    uint32_t len = (uint32_t)f[28] | (uint32_t)f[29] << 8 | (uint32_t)f[30] << 16 | (uint32_t)f[31] << 24;
    uint32_t magic = (uint32_t)f[0] | (uint32_t)f[1] << 8 | (uint32_t)f[2] << 16 | (uint32_t)f[3] << 24;
    if (magic == HAL_IMAGE_MAGIC && len % 4u == 0 && len <= slot_size(0) &&
        len <= (uint32_t)(uintptr_t)__factory_staging_size) {
        (void)f_program(NULL, 0, 0, f, len); /* the bootloader's rules judge it like any slot */
    }
}

static void reset(void)
{
    stm32f4_reset_now();
}

static void no_watchdog(void)
{
}

static void watchdog_for_image(void)
{
    qemu_iwdg_start(IMAGE_WATCHDOG_MS);
}

/* SysTick at 40 kHz, as the application's tick: under -icount QEMU hands
 * the serial line's bytes to the USART only between the CPU's time
 * slices, which end at the next timer event; without one every 25 us of
 * virtual time the host's bytes trickle in one per slice (a transfer's
 * window then takes seconds and the host gives up). It also wakes the
 * window's WFI (boot_core.h, idle). */
void SysTick_Handler(void);
void SysTick_Handler(void)
{
}

static void systick_start(void)
{
    qemu_systick_regs *st = QEMU_SYSTICK;
    reg_wr(&st->CTRL, 0);
    reg_wr(&st->LOAD, QEMU_CORE_HZ / 40000u - 1u);
    reg_wr(&st->VAL, 0);
    reg_wr(&st->CTRL, SYSTICK_CTRL_CLKSOURCE | SYSTICK_CTRL_TICKINT | SYSTICK_CTRL_ENABLE);
}

/* Before starting an image directly (boot_core.h): SysTick and the
 * USART's interrupt off, nothing pending; the USART and TIM5 stay
 * configured (the application sets both up again), TIM2 untouched. */
static void quiesce(void)
{
    reg_wr(&QEMU_SYSTICK->CTRL, 0);
    nvic_disable(QEMU_IRQN_USART1);
    nvic_clear_pending(QEMU_IRQN_USART1);
    reg_wr(&STM32F4_SCB->ICSR, 1u << 25); /* PENDSTCLR */
    __asm volatile("dsb\n\tisb" ::: "memory");
}

static void idle(void)
{
    __asm volatile("wfi" ::: "memory");
}

/* The diagnostics block the adapter's counters go to (hal_tick.c's in the
 * application; the bootloader's own here). */
volatile qemu_diag_block qemu_diag;

/* SLCAN !T (stop the tick, for the tests): there is no tick here. */
bool qemu_tick_stop(void)
{
    return false;
}

/* The bootloader drives nothing. */
void stm32f4_board_safe_outputs(void)
{
}

/* hal_nvm.c's and hal_cset_nvm.c's guard (no flash writes with the outputs
 * on): off. */
bool hal_pwm_enabled(void)
{
    return false;
}

int main(void)
{
    qemu_iwdg_stop(); /* a system reset stops the IWDG */
    const boot_board b = {
        .board_id = HAL_IMAGE_BOARD_QEMU_NETDUINOPLUS2,
        .board_name = QEMU_BOARD_NAME,
        .version = FW_VERSION,
        .slot_addr = {(uint32_t)(uintptr_t)__image_slot_a, (uint32_t)(uintptr_t)__image_slot_b},
        .slot_size = {slot_size(0), slot_size(1)},
        .writable = {true, true},
        .slot_mem = {__image_slot_a, __image_slot_b},
        .ram_start = (uint32_t)(uintptr_t)__sram_start,
        .ram_end = (uint32_t)(uintptr_t)__image_slot_b, /* the application's RAM: 16 KiB */
        .flash = &slots,
        .pub = boot_key_of(&__boot_key),
        .counter = qemu_counter_flash(),
        .kick = no_watchdog,
        .watchdog_start = watchdog_for_image,
        .idle = idle,
        .quiesce = quiesce,
        .reset = reset,
        .start = boot_cm4_start,
        .shared = &__boot_shared,
    };
    uint32_t vtor, sp, pc, req, started;
    if (boot_early(&b, &vtor, &sp, &pc) >= 0) {
        boot_cm4_start(vtor, sp, pc);
    }
    if (!boot_shared_get(&__boot_shared, &req, &started)) {
        cold_start(); /* SRAM came up zero */
    }

    qemu_timebase_init();
    qemu_can_init();
    systick_start();
    uint32_t node, bitrate;
    boot_config_can(&node, &bitrate);
    const hal_can_filter filters[2] = {{.match = (uint16_t)(node << 5), .mask = 0x7F0}, {.match = 0, .mask = 0x7F0}};
    if (hal_can_start(bitrate, filters, 2) != 0 && hal_can_start(BOOT_DEFAULT_BITRATE, filters, 2) != 0) {
        /* the adapter serves the host either way */
    }
    boot_main(&b, node);
    stm32f4_reset_now();
}
