/* hal_board.h - board bring-up, interrupt masking, fault record.
 *
 * hal_board_init() brings up clocks, pins and the peripherals the other HAL
 * calls need, with every power output off. */
#ifndef HAL_BOARD_H
#define HAL_BOARD_H

#include <stdint.h>

/* INIT, once. Clocks, pins, peripherals; bridge outputs off. */
void hal_board_init(void);

/* A short name of the board ("stm32f405-feeder", "host-sim", ...). Any. */
const char *hal_board_name(void);

/* The MCU's unique id, 96 bits (HAL_UID_BYTES): on the STM32F4 the
 * factory-programmed UID (RM0090 39.1: the words at 0x1FFF7A10, 0x14,
 * 0x18, each little-endian, in that order); where there is no such chip a
 * fixed value per instance (host-sim: per simulated node; QEMU: the one
 * its launcher gives, boards/qemu-netduinoplus2/README.md). The same on
 * every call and across resets. INIT or BACKGROUND. */
enum { HAL_UID_BYTES = 12 };
void hal_board_uid(uint8_t uid[HAL_UID_BYTES]);

/* Masks the interrupts that may call into the firmware (TICK, ISR) and
 * returns the previous mask for hal_irq_restore(). BACKGROUND, for a few
 * instructions only (it delays the tick). Nests. */
uint32_t hal_irq_save(void);
void hal_irq_restore(uint32_t saved);

/* Why the previous run ended, as the fault handlers recorded it before the
 * reset (HAL_RESET_*), and the faulting address where known (the stacked
 * PC of the faulting instruction for HAL_RESET_HARD_FAULT, else 0). INIT
 * or BACKGROUND. Cleared by reading (app_init reads it once and keeps it
 * for the Diag message). */
enum {
    HAL_RESET_POWER_ON = 0,
    HAL_RESET_WATCHDOG = 1,
    HAL_RESET_HARD_FAULT = 2,
    HAL_RESET_SOFTWARE = 3,
    HAL_RESET_OTHER = 4,
};
uint32_t hal_reset_cause(uint32_t *fault_address);

/* INIT or BACKGROUND, not cleared by reading: the exception number of the
 * CPU fault behind the last reset (ARMv7-M numbering: 2 NMI, 3 HardFault,
 * 4 MemManage, 5 BusFault, 6 UsageFault, 16 + n an unhandled interrupt n;
 * 0 for a board's own watchdog emulation, HAL_FAULT_ASSERT for a failed
 * FW_ASSERT: firmware/base/assert.h), or HAL_FAULT_NONE if the last reset
 * was not a fault. */
enum { HAL_FAULT_NONE = 0xFFu, HAL_FAULT_ASSERT = 1u };
uint32_t hal_fault_exception(void);

/* The core clock's source. Anything but HAL_CLOCK_CRYSTAL (or
 * HAL_CLOCK_FIXED, an emulator's or simulator's clock that can not fail) is
 * a degraded board: an RC oscillator's +-1 % moves the PWM frequency and
 * the CAN bit timing, and the HSI alone (16 MHz, no PLL) leaves the tick
 * far too slow to finish in its period. */
enum {
    HAL_CLOCK_CRYSTAL = 0,      /* the PLL on the external crystal, as designed */
    HAL_CLOCK_INTERNAL_PLL = 1, /* the crystal failed: the PLL on the internal RC */
    HAL_CLOCK_INTERNAL = 2,     /* the PLL failed too: the internal RC alone */
    HAL_CLOCK_FIXED = 3,        /* emulated or simulated: nothing to fail */
};
/* INIT or BACKGROUND (after hal_board_init). */
uint32_t hal_clock_source(void);

/* BACKGROUND, the main loop's only: waits until the next interrupt (the
 * tick's comes every period, so at most one tick period), or returns at
 * once on a board whose main loop must keep polling. An interrupt that
 * came just before the wait delays the main loop's next pass by at most
 * that period. */
void hal_board_idle(void);

/* Resets the MCU (after a configuration change that needs it). BACKGROUND.
 * Does not return on a board; host-sim records it and returns. */
void hal_system_reset(void);

#endif
