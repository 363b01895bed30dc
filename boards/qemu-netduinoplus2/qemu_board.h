/* qemu_board.h - the qemu-netduinoplus2 board: QEMU's netduinoplus2 machine
 * (an STM32F405RG) as far as QEMU 7.2 models it, and what this board does
 * with each part. The README has the whole picture; the numbers live here.
 *
 * Modelled by QEMU and used here (registers as in RM0090):
 *   TIM2      the control tick (update interrupt), see hal_tick.c
 *   TIM5      the microsecond clock of hal_time_us()
 *   USART1    the SLCAN adapter link (QEMU -serial), see hal_can.c
 *   SysTick   the tick's fall-back source (hal_tick.c explains when)
 * Not modelled (reads 0, writes ignored): RCC, PWR, flash interface, IWDG,
 * GPIO, bxCAN, TIM1/TIM8. The board therefore keeps its outputs, sensor,
 * watchdog and configuration slots in memory. */
#ifndef QEMU_BOARD_H
#define QEMU_BOARD_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_can.h"
#include "hal/hal_pwm.h"
#include "boards/stm32f4/reg.h"
#include "boards/stm32f4/regs_tim.h"

#define QEMU_BOARD_NAME "qemu-netduinoplus2"

/* ---- clocks (fixed by QEMU's models, not by the RCC) ----
 * The netduinoplus2 machine feeds the core and SysTick 168 MHz; the
 * STM32F2xx timer model counts at its "clock-frequency" property, 1 GHz,
 * whatever the RCC or APB dividers would say. With -icount shift=3 one
 * instruction is 8 ns of virtual time (125 MIPS). */
#define QEMU_CORE_HZ  168000000u
#define QEMU_TIMER_HZ 1000000000u

/* ---- interrupt numbers (RM0090 Table 61) and priorities ---- */
enum {
    QEMU_IRQN_TIM2 = 28,
    QEMU_IRQN_USART1 = 37,
};
#define QEMU_PRIO_TICK  0u /* the control tick preempts everything */
#define QEMU_PRIO_USART 8u

/* ---- TIM5 (RM0090 18.4; same layout as TIM2) ---- */
#define QEMU_TIM5 STM32F4_PERIPH(stm32f4_tim_regs, 0x40000C00u)

/* ---- USART1 (RM0090 30.6) ---- */
typedef struct {
    reg32 SR;   /* 0x00 */
    reg32 DR;   /* 0x04 */
    reg32 BRR;  /* 0x08 */
    reg32 CR1;  /* 0x0C */
    reg32 CR2;  /* 0x10 */
    reg32 CR3;  /* 0x14 */
    reg32 GTPR; /* 0x18 */
} qemu_usart_regs;

#define QEMU_USART1 STM32F4_PERIPH(qemu_usart_regs, 0x40011000u)

#define USART_SR_ORE     (1u << 3)
#define USART_SR_RXNE    (1u << 5)
#define USART_SR_TC      (1u << 6)
#define USART_SR_TXE     (1u << 7)
#define USART_CR1_RE     (1u << 2)
#define USART_CR1_TE     (1u << 3)
#define USART_CR1_RXNEIE (1u << 5)
#define USART_CR1_TXEIE  (1u << 7)
#define USART_CR1_UE     (1u << 13)

/* ---- SysTick (ARMv7-M B3.3), on the 168 MHz core clock ---- */
typedef struct {
    reg32 CTRL;  /* 0x00 */
    reg32 LOAD;  /* 0x04 */
    reg32 VAL;   /* 0x08 */
    reg32 CALIB; /* 0x0C */
} qemu_systick_regs;

#define QEMU_SYSTICK           STM32F4_PERIPH(qemu_systick_regs, 0xE000E010u)
#define SYSTICK_CTRL_ENABLE    (1u << 0)
#define SYSTICK_CTRL_TICKINT   (1u << 1)
#define SYSTICK_CTRL_CLKSOURCE (1u << 2) /* the core clock */
#define SCB_ICSR_PENDSTSET     (1u << 26)
#define SCB_SHPR3_SYSTICK_POS  24u /* SysTick's priority byte in SHPR3 */

/* RCC enables (RM0090 7.3.13, 7.3.14). QEMU ignores them; silicon needs them. */
#define QEMU_RCC_APB1ENR_TIM5EN   (1u << 3)
#define QEMU_RCC_APB2ENR_USART1EN (1u << 4)

/* 115200 bit/s from PCLK2 = the 16 MHz HSI (no clock set-up is done):
 * USARTDIV = 16 MHz / (16 * 115200) = 8.68 -> mantissa 8, fraction 11/16
 * (0.6 % fast). QEMU ignores BRR: its serial line has no bit rate. */
#define QEMU_USART1_BRR ((8u << 4) | 11u)

/* ---- the fixed analog front end (hal_adc.c) ----
 * the reference board's scales (board_analog.h): 81.37 mV per bus count,
 * 806 uA per current count around 2048. The samples: accelerometer at its
 * zero offset, the bus at 300 V (3687 counts), no current. */
#define QEMU_ADC_MOTION  2048u
#define QEMU_ADC_VBUS    3687u
#define QEMU_ADC_CURRENT 2048u

/* ---- board internals shared between the board's files ---- */

/* hal_tick.c: the applied duties (latched from the pending ones at each
 * tick), for a debugger: `p qemu_pwm_applied` in gdb. */
extern volatile hal_pwm_duty qemu_pwm_applied;
void qemu_pwm_latch(void);
extern volatile bool qemu_pwm_on; /* the outputs' enable: a store turns them off */

/* tick/hal_watchdog.c: the watchdog counted on its own clock (hal_tick.c:
 * SysTick at QEMU_WDG_CLOCK_HZ while the tick is TIM2 or before the tick
 * starts; the tick itself when SysTick is the tick).
 *
 * The emulated IWDG: QEMU models none, so the watchdog's state is a block
 * at a fixed address (keep.ld, qemu_iwdg) that belongs to the chip, not to
 * an image, as the IWDG's registers do: the bootloader stops it at every
 * reset (a system reset stops the IWDG) and starts it before it starts an
 * image (qemu_iwdg_start: an image that hangs before its own
 * hal_watchdog_start is reset too, and on trial that rejects it); the
 * image counts it from its hal_board_init on (qemu_watchdog_resume: its
 * SysTick is the IWDG's clock). Under QEMU a hang before hal_board_init
 * (in the start-up code) is therefore not caught; on the real board the
 * IWDG has its own oscillator and catches it. */
#define QEMU_WDG_CLOCK_HZ 1000u
#define QEMU_IWDG_MAGIC   0x47445749u /* "IWDG": running */
typedef struct {
    uint32_t magic;      /* QEMU_IWDG_MAGIC while it runs, else stopped */
    uint32_t timeout_ms; /* the timeout */
    uint32_t clock_hz;   /* of the clock that counts it, 0: none yet */
    uint32_t limit;      /* counts of that clock to the reset */
    uint32_t count;      /* counts since the last kick */
    uint32_t reserved[11];
} qemu_iwdg_block;
extern volatile qemu_iwdg_block qemu_iwdg;
void qemu_iwdg_stop(void);                 /* the bootloader, at reset */
void qemu_iwdg_start(uint32_t timeout_ms); /* the bootloader, before an image starts */
void qemu_watchdog_resume(void);           /* INIT (hal_board_init): count a running one */
void qemu_watchdog_arm(uint32_t clock_hz); /* INIT: the clock that counts it */
void qemu_watchdog_count(void);            /* the watchdog's clock interrupt */
void qemu_systick_watchdog_clock(void);    /* hal_tick.c: SysTick at QEMU_WDG_CLOCK_HZ */

/* hal_tick.c: masks the tick's interrupt (the SLCAN debug command !T, for
 * the watchdog test: the watchdog then resets the board). false, nothing
 * done, if the watchdog's clock is the tick itself (SysTick fall-back). */
bool qemu_tick_stop(void);

/* hal_io.c: the digital inputs' stand-in (QEMU has no GPIO model): the
 * SLCAN debug command !Ixx sets their levels (bit n: input n of hal_io.h);
 * each change is an edge, timed on TIM5 when the command is handled.
 * Called from the USART interrupt only (the edge queue's one producer). */
void qemu_io_set_inputs(uint32_t levels);
/* The outputs (hal_io_set_outputs), for a debugger or the monitor. */
extern volatile uint32_t qemu_io_outputs;

/* hal_board_uid: "QEMU", four zero bytes, then the instance number
 * (big-endian) from this block in .noinit, which the launcher writes
 * before the CPU starts (QEMU's generic loader: -device
 * loader,addr=ADDR,data=0x44495551,data-len=4 and ADDR + 4 the instance,
 * ADDR the symbol's address, arm-none-eabi-nm); instance 0 without it. */
#define QEMU_UID_MAGIC 0x44495551u /* "QUID" */
typedef struct {
    uint32_t magic;
    uint32_t instance;
} qemu_uid_block;
extern volatile qemu_uid_block qemu_uid;

/* hal_nvm.c: the RAM slots' power-on state. */
void qemu_nvm_init(void);
void qemu_cset_init(void); /* the coefficient-set RAM slots (hal_cset_nvm.c) */

/* hal_time.c: TIM5 at 1 MHz. */
void qemu_timebase_init(void);

/* hal_can.c: USART1 and the SLCAN adapter. */
void qemu_can_init(void);

/* Diagnostics: one block at a fixed symbol, for gdb (`p qemu_diag`) and
 * for the end-to-end test, which reads it through QEMU's monitor (`xp`
 * at the address `nm` gives). Layout fixed: words in this order. */
typedef enum {
    QEMU_TICK_NONE = 0,
    QEMU_TICK_TIM2 = 1,    /* the TIM2 update interrupt (normal) */
    QEMU_TICK_SYSTICK = 2, /* the fall-back (hal_tick.c) */
} qemu_tick_source;

#define QEMU_DIAG_MAGIC 0x51444941u /* "QDIA" */

typedef struct {
    uint32_t magic;          /* QEMU_DIAG_MAGIC once hal_board_init ran */
    uint32_t tick_source;    /* qemu_tick_source */
    uint32_t tick_hz;        /* the rate running (hal_tick_hz) */
    uint32_t ticks;          /* ticks since hal_tick_start */
    uint32_t tick_overruns;  /* a tick still pending when one returned */
    uint32_t watchdog_limit; /* watchdog timeout in ticks (0: not started) */
    uint32_t can_unheard;    /* frames sent with the SLCAN channel closed */
    uint32_t usart_overruns; /* USART1 ORE seen */
} qemu_diag_block;

extern volatile qemu_diag_block qemu_diag;

#endif
