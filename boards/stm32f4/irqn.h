/* irqn.h - STM32F405/407 interrupt numbers (RM0090 12.2, Table 61, the
 * vector table for STM32F405xx/07xx and STM32F415xx/17xx) and the handler
 * names startup.c puts in the vector table. Every handler is a weak alias
 * of Default_Handler unless a driver defines it. */
#ifndef STM32F4_IRQN_H
#define STM32F4_IRQN_H

enum {
    IRQN_WWDG = 0,
    IRQN_FLASH = 4,
    IRQN_RCC = 5,
    IRQN_ADC = 18, /* ADC1, ADC2, ADC3 global */
    IRQN_CAN1_TX = 19,
    IRQN_CAN1_RX0 = 20,
    IRQN_CAN1_RX1 = 21,
    IRQN_CAN1_SCE = 22,
    IRQN_TIM1_BRK_TIM9 = 24,
    IRQN_TIM1_UP_TIM10 = 25,
    IRQN_TIM2 = 28,
    IRQN_TIM8_BRK_TIM12 = 43,
    IRQN_TIM8_UP_TIM13 = 44,
    IRQN_FPU = 81,
    IRQN_COUNT = 82,
};

/* Handlers a driver may define (any other IRQ goes to Default_Handler). */
void Reset_Handler(void);
void NMI_Handler(void);
void HardFault_Handler(void);
void MemManage_Handler(void);
void BusFault_Handler(void);
void UsageFault_Handler(void);
void Default_Handler(void);
void ADC_IRQHandler(void);
void CAN1_TX_IRQHandler(void);
void CAN1_RX0_IRQHandler(void);
void CAN1_SCE_IRQHandler(void);
void EXTI0_IRQHandler(void);
void EXTI1_IRQHandler(void);
void EXTI3_IRQHandler(void);
void EXTI4_IRQHandler(void);
void EXTI9_5_IRQHandler(void);

#endif
