/* hal_tick.c - hal_tick.h: the control tick from TIM2's update interrupt
 * (SysTick as the fall-back), the duties latched at each tick.
 *
 * QEMU 7.2's STM32F2xx timer model counts at 1 GHz (its clock-frequency
 * property), ignores the prescaler preload and CNT's wrap at ARR, and
 * re-arms its update alarm every (ARR + tick_offset) ns, where tick_offset
 * is the counter's origin: the virtual time of the timer's last reset, or
 * of the last guest write to CNT, PSC or EGR. So:
 *   - ARR holds the period in nanoseconds (not period - 1), and this code
 *     never writes CNT, PSC or EGR of TIM2 (they would move the origin);
 *   - after QEMU starts, the origin is 0 and the rate is exact (40 kHz:
 *     ARR = 25000, 40000 updates per virtual second, measured);
 *   - after a software reset (SYSRESETREQ: hal_system_reset(), a fault,
 *     the watchdog) the origin is the reset time, seconds into the run,
 *     and the "period" becomes that long: TIM2 can not make the tick any
 *     more (the guest can not see the absolute time to undo it).
 * hal_tick_start() therefore checks that the first update arrives within
 * 1.5 periods (on the TIM5 microsecond clock, a bounded wait of at most 4
 * periods); if not, it stops TIM2 and runs the tick from SysTick instead,
 * which QEMU models exactly (reload + 1 core cycles at 168 MHz) across
 * resets. qemu_diag.tick_source tells which one runs.
 *
 * On each tick: the duties written by the previous tick are latched, the
 * watchdog is counted, the firmware's function runs. Overruns (the next
 * update already pending when it returns) are counted. */
#include <stddef.h>
#include <stdint.h>

#include "hal/hal_board.h"
#include "hal/hal_pwm.h"
#include "hal/hal_tick.h"
#include "hal/hal_time.h"
#include "boards/stm32f4/nvic.h"
#include "boards/qemu-netduinoplus2/qemu_board.h"
#include "boards/stm32f4/regs_core.h"
#include "boards/stm32f4/regs_rcc.h"
#include "boards/stm32f4/regs_tim.h"

/* The start-up check's bounds: the first update within 1.5 periods; give
 * up after 4 (or this many polls, should TIM5 not run). */
#define CHECK_PERIODS_MAX 4u
#define CHECK_POLLS_MAX   200000u

volatile qemu_diag_block qemu_diag;

static volatile hal_tick_fn tick_fn;

static void tick(void)
{
    qemu_diag.ticks = qemu_diag.ticks + 1u;
    qemu_pwm_latch();
    if (qemu_diag.tick_source == QEMU_TICK_SYSTICK) {
        qemu_watchdog_count(); /* no other clock for it (hal_watchdog.c) */
    }
    tick_fn();
}

void TIM2_IRQHandler(void);
void TIM2_IRQHandler(void)
{
    stm32f4_tim_regs *t = STM32F4_TIM2;
    if (!(reg_rd(&t->SR) & TIM_SR_UIF)) {
        return;
    }
    reg_wr(&t->SR, ~TIM_SR_UIF); /* rc_w0 */
    tick();
    if (reg_rd(&t->SR) & TIM_SR_UIF) {
        qemu_diag.tick_overruns++;
    }
}

void SysTick_Handler(void);
void SysTick_Handler(void)
{
    if (qemu_diag.tick_source != QEMU_TICK_SYSTICK) {
        qemu_watchdog_count(); /* the watchdog's own 1 kHz clock */
        return;
    }
    tick();
    if (reg_rd(&STM32F4_SCB->ICSR) & SCB_ICSR_PENDSTSET) {
        qemu_diag.tick_overruns++;
    }
}

/* TIM2 with its update every arr ns; true if the first update came in time
 * (then it runs on, interrupt not yet enabled), false (TIM2 stopped). */
static bool tim2_start(uint32_t arr, uint32_t period_us)
{
    stm32f4_tim_regs *t = STM32F4_TIM2;
    reg_set(&STM32F4_RCC->APB1ENR, RCC_APB1ENR_TIM2EN);
    (void)reg_rd(&STM32F4_RCC->APB1ENR);
    reg_wr(&t->CR1, 0);
    reg_wr(&t->DIER, TIM_DIER_UIE);
    reg_wr(&t->SR, 0);
    reg_wr(&t->CR1, TIM_CR1_CEN);
    uint32_t t0 = hal_time_us();
    reg_wr(&t->ARR, arr); /* QEMU (re)arms its alarm on this write */
    uint32_t dt = 0;
    bool seen = false;
    for (uint32_t i = 0; i < CHECK_POLLS_MAX && !seen; i++) {
        dt = hal_time_us() - t0;
        seen = (reg_rd(&t->SR) & TIM_SR_UIF) != 0;
        if (dt > CHECK_PERIODS_MAX * period_us) {
            break;
        }
    }
    if (seen && dt <= period_us + period_us / 2u) {
        return true;
    }
    reg_wr(&t->CR1, 0);
    reg_wr(&t->DIER, 0);
    reg_wr(&t->SR, 0);
    return false;
}

/* SysTick's interrupt every reload core cycles, at the tick's priority. */
static void systick_start(uint32_t reload)
{
    qemu_systick_regs *st = QEMU_SYSTICK;
    reg_mod(&STM32F4_SCB->SHPR[2], 0xFFu << SCB_SHPR3_SYSTICK_POS,
            (QEMU_PRIO_TICK << (8u - STM32F4_NVIC_PRIO_BITS)) << SCB_SHPR3_SYSTICK_POS);
    reg_wr(&st->CTRL, 0);
    reg_wr(&st->LOAD, reload - 1u);
    reg_wr(&st->VAL, 0);
    reg_wr(&st->CTRL, SYSTICK_CTRL_CLKSOURCE | SYSTICK_CTRL_TICKINT | SYSTICK_CTRL_ENABLE);
}

void qemu_systick_watchdog_clock(void)
{
    systick_start(QEMU_CORE_HZ / QEMU_WDG_CLOCK_HZ);
}

int hal_tick_start(uint32_t tick_hz, hal_tick_fn fn)
{
    if (qemu_diag.tick_source != QEMU_TICK_NONE || fn == NULL || tick_hz < HAL_TICK_HZ_MIN ||
        tick_hz > HAL_TICK_HZ_MAX) {
        return -1;
    }
    tick_fn = fn;
    uint32_t arr = (QEMU_TIMER_HZ + tick_hz / 2u) / tick_hz;
    uint32_t period_us = (1000000u + tick_hz / 2u) / tick_hz;
    if (tim2_start(arr, period_us)) {
        qemu_diag.tick_hz = QEMU_TIMER_HZ / arr;
        qemu_diag.tick_source = QEMU_TICK_TIM2;
        reg_wr(&STM32F4_TIM2->SR, ~TIM_SR_UIF);
        nvic_set_priority(QEMU_IRQN_TIM2, QEMU_PRIO_TICK);
        nvic_clear_pending(QEMU_IRQN_TIM2);
        nvic_enable(QEMU_IRQN_TIM2);
        systick_start(QEMU_CORE_HZ / QEMU_WDG_CLOCK_HZ); /* the watchdog's clock */
        qemu_watchdog_arm(QEMU_WDG_CLOCK_HZ);
    } else {
        uint32_t reload = (QEMU_CORE_HZ + tick_hz / 2u) / tick_hz;
        qemu_diag.tick_hz = QEMU_CORE_HZ / reload;
        qemu_diag.tick_source = QEMU_TICK_SYSTICK;
        systick_start(reload);
        qemu_watchdog_arm(qemu_diag.tick_hz);
    }
    return 0;
}

bool qemu_tick_stop(void)
{
    if (qemu_diag.tick_source != QEMU_TICK_TIM2) {
        return false;
    }
    nvic_disable(QEMU_IRQN_TIM2);
    return true;
}

uint32_t hal_tick_overruns(void)
{
    return qemu_diag.tick_overruns;
}

/* QEMU's cycle counter does not follow the guest's instructions (TCG): no
 * meaningful time to report. */
uint32_t hal_tick_worst_ns(void)
{
    return 0;
}

uint32_t hal_tick_hz(void)
{
    return qemu_diag.tick_source != QEMU_TICK_NONE ? qemu_diag.tick_hz : 0;
}

/* ---- hal_pwm.h: the bridge as memory ----
 * No bridge and no PWM timer (QEMU has no TIM1/TIM8): the duties are
 * stored, latched into qemu_pwm_applied at the next tick as the PWM
 * preloads would be, and go nowhere. There is no break input, so the
 * break never latches. */
static hal_pwm_duty pending = {{32768, 32768}, {32768, 32768}};
volatile hal_pwm_duty qemu_pwm_applied = {{32768, 32768}, {32768, 32768}};
volatile bool qemu_pwm_on;

void qemu_pwm_latch(void)
{
    qemu_pwm_applied = pending;
}

void hal_pwm_write(const hal_pwm_duty *d)
{
    pending = *d;
}

bool hal_pwm_enable(bool on)
{
    qemu_pwm_on = on;
    return true;
}

bool hal_pwm_enabled(void)
{
    return qemu_pwm_on;
}

bool hal_pwm_break_latched(void)
{
    return false;
}

bool hal_pwm_break_clear(void)
{
    return true;
}
