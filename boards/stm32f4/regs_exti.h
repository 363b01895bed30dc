/* regs_exti.h - the external interrupt controller and the system
 * configuration controller's EXTI port selection (RM0090 12.3, registers
 * 12.3.7, map Table 62; SYSCFG 9.2, EXTICR 9.2.3-9.2.6). */
#ifndef STM32F4_REGS_EXTI_H
#define STM32F4_REGS_EXTI_H

#include <stddef.h>
#include <stdint.h>

#include "boards/stm32f4/reg.h"

typedef struct {
    reg32 IMR;   /* 0x00: interrupt mask (1: line enabled) */
    reg32 EMR;   /* 0x04: event mask */
    reg32 RTSR;  /* 0x08: rising-edge trigger */
    reg32 FTSR;  /* 0x0C: falling-edge trigger */
    reg32 SWIER; /* 0x10: software interrupt */
    reg32 PR;    /* 0x14: pending, rc_w1 */
} stm32f4_exti_regs;
_Static_assert(offsetof(stm32f4_exti_regs, PR) == 0x14, "EXTI layout");

typedef struct {
    reg32 MEMRMP;    /* 0x00 */
    reg32 PMC;       /* 0x04 */
    reg32 EXTICR[4]; /* 0x08..0x14: 4 bits per line, lines 0-3, 4-7, 8-11, 12-15; the port (0 = A ... 8 = I) */
    reg32 RESERVED[2];
    reg32 CMPCR; /* 0x20 */
} stm32f4_syscfg_regs;
_Static_assert(offsetof(stm32f4_syscfg_regs, CMPCR) == 0x20, "SYSCFG layout");

#define STM32F4_EXTI   STM32F4_PERIPH(stm32f4_exti_regs, 0x40013C00u)
#define STM32F4_SYSCFG STM32F4_PERIPH(stm32f4_syscfg_regs, 0x40013800u)

#define RCC_APB2ENR_SYSCFGEN (1u << 14)

/* The EXTI lines with an interrupt of their own, and the shared ones
 * (RM0090 Table 61). */
enum {
    IRQN_EXTI0 = 6,
    IRQN_EXTI1 = 7,
    IRQN_EXTI2 = 8,
    IRQN_EXTI3 = 9,
    IRQN_EXTI4 = 10,
    IRQN_EXTI9_5 = 23,
    IRQN_EXTI15_10 = 40,
};

/* The STM32F4's unique device id (RM0090 39.1): three words. */
#define STM32F4_UID_BASE 0x1FFF7A10u

#endif
