/* reset_cause.h - why the last run ended: the fault record's layout and
 * its decoding together with RCC_CSR into the HAL's HAL_RESET_* causes.
 * Pure functions, tested on the host. */
#ifndef STM32F4_RESET_CAUSE_H
#define STM32F4_RESET_CAUSE_H

#include <stdbool.h>
#include <stdint.h>

#define STM32F4_FAULT_MAGIC 0xFA17C0DEu

/* Exception numbers (ARMv7-M B1.5.2), as recorded in .exception. */
enum {
    STM32F4_EXC_ASSERT = 1, /* a failed FW_ASSERT (no CPU exception has 1: Reset); pc its call site */
    STM32F4_EXC_NMI = 2,
    STM32F4_EXC_HARDFAULT = 3,
    STM32F4_EXC_MEMMANAGE = 4,
    STM32F4_EXC_BUSFAULT = 5,
    STM32F4_EXC_USAGEFAULT = 6,
    STM32F4_EXC_IRQ0 = 16, /* 16 + n: interrupt n had no handler */
};

typedef struct {
    uint32_t magic;     /* STM32F4_FAULT_MAGIC when the record is valid */
    uint32_t exception; /* STM32F4_EXC_*, or another exception number with no handler */
    uint32_t pc;        /* stacked PC: the faulting instruction (the next one after an
                                imprecise bus fault); 0 if the stack frame was unreadable */
    uint32_t lr;        /* stacked LR (the caller) */
    uint32_t xpsr;
    uint32_t cfsr;          /* SCB->CFSR: MemManage, BusFault, UsageFault status */
    uint32_t hfsr;          /* SCB->HFSR */
    uint32_t fault_address; /* SCB->MMFAR or ->BFAR when CFSR says it is valid, else 0 */
    uint32_t check;         /* stm32f4_fault_check() of the fields above */
} stm32f4_fault_record;

/* The check word: the complement of the XOR of every other field. */
uint32_t stm32f4_fault_check(const stm32f4_fault_record *r);

/* A record written by the fault handler (magic and check word right). */
bool stm32f4_fault_valid(const stm32f4_fault_record *r);

/* The HAL cause for the RCC_CSR flags csr and the record rec (NULL if
 * none), and in *address the faulting PC for HAL_RESET_HARD_FAULT, else 0:
 *   power-on or brown-out flag  -> HAL_RESET_POWER_ON (RAM is not trusted)
 *   a valid fault record        -> HAL_RESET_HARD_FAULT (any CPU fault, NMI,
 *                                  unexpected interrupt)
 *   IWDG or WWDG flag           -> HAL_RESET_WATCHDOG
 *   software reset flag         -> HAL_RESET_SOFTWARE (hal_system_reset)
 *   anything else (NRST pin, low-power reset) -> HAL_RESET_OTHER
 * The pin flag is ignored while another is set: every internal reset also
 * drives NRST low (RM0090 7.1.2). */
uint32_t stm32f4_reset_decode(uint32_t csr, const stm32f4_fault_record *rec, uint32_t *address);

#endif
