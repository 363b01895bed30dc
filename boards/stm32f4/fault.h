/* fault.h - the CPU fault handlers and the record they leave for the next
 * boot.
 *
 * NMI (the clock security system), HardFault, MemManage, BusFault,
 * UsageFault and any interrupt without a handler end in one place that
 *   1. turns the power outputs off (stm32f4_board_safe_outputs(), which the
 *      board provides: on the feeder, MOE off on TIM1 and TIM8),
 *   2. writes a stm32f4_fault_record to a .noinit RAM section that the
 *      start-up code does not clear, with a magic word and a check word,
 *   3. resets the MCU (SYSRESETREQ).
 * It runs on a fresh stack (the top of the stack region), so a stack
 * overflow still gets recorded. A failed FW_ASSERT (firmware/base/assert.h,
 * fw_assert_failed here) records itself the same way, with exception
 * STM32F4_EXC_ASSERT, pc its call site and lr its line, then leaves the
 * reset to the watchdog. On the next boot stm32f4_reset_capture()
 * reads the record and RCC_CSR's reset flags once, clears both, and keeps
 * the result for hal_reset_cause(). */
#ifndef STM32F4_FAULT_H
#define STM32F4_FAULT_H

#include <stdint.h>

#include "boards/stm32f4/reset_cause.h"

/* Provided by the board: every power output off, at once. Called from the
 * fault handlers (any state, interrupts possibly masked, peripherals
 * possibly unclocked) and before a software reset, so it only writes
 * registers: no locks, no waits, no calls. */
void stm32f4_board_safe_outputs(void);

/* INIT, first thing in hal_board_init(): reads and clears the reset flags
 * and the fault record (idempotent; hal_reset_cause() calls it too). */
void stm32f4_reset_capture(void);

/* INIT or BACKGROUND: the complete record of the fault that caused the
 * last reset, or NULL (a diagnostic beyond hal_reset_cause()). */
const stm32f4_fault_record *stm32f4_last_fault(void);

/* The assembly entry for exceptions without a handler of their own. */
void stm32f4_unexpected_entry(void);

/* The C half of the handlers (called from their assembly entry). */
void stm32f4_fault_handler(const uint32_t *frame, uint32_t exception) __attribute__((noreturn));

#endif
