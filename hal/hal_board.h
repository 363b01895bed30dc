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

/* Masks the interrupts that may call into the firmware (TICK, ISR) and
 * returns the previous mask for hal_irq_restore(). BACKGROUND, for a few
 * instructions only (it delays the tick). Nests. */
uint32_t hal_irq_save(void);
void hal_irq_restore(uint32_t saved);

/* Why the previous run ended, as the fault handlers recorded it before the
 * reset (HAL_RESET_*), and the faulting address where known. INIT or
 * BACKGROUND. Cleared by reading. */
enum {
    HAL_RESET_POWER_ON = 0,
    HAL_RESET_WATCHDOG = 1,
    HAL_RESET_HARD_FAULT = 2,
    HAL_RESET_SOFTWARE = 3,
    HAL_RESET_OTHER = 4,
};
uint32_t hal_reset_cause(uint32_t *fault_address);

/* Resets the MCU (after a configuration change that needs it). BACKGROUND.
 * Does not return on a board; host-sim records it and returns. */
void hal_system_reset(void);

#endif
