/* hal_stub.c - the HAL as Frama-C EVA sees it on the tick path: every
 * input any value the hardware can give (ADC counts 0..4095, break and
 * enable results either way), the scales the reference board's own
 * (boards/stm32f405-feeder/board_config.h, the formulas of its hal_adc.c),
 * critical sections trivial (EVA runs one thread; the tick's preemption of
 * BACKGROUND is modelled by the harness calling the two in any order). */
#include "__fc_builtin.h"

#include "boards/stm32f405-feeder/board_config.h"
#include "hal/hal.h"

void hal_adc_read(hal_adc_sample *s)
{
    s->motion = (uint16_t)Frama_C_interval(0, HAL_ADC_MAX);
    s->vbus = (uint16_t)Frama_C_interval(0, HAL_ADC_MAX);
    s->current = (uint16_t)Frama_C_interval(0, HAL_ADC_MAX);
}

#define LSB_NUM_uV ((uint64_t)FEEDER_VREF_uV)
#define LSB_DEN    4096u
static const hal_adc_scale scales = {
    .vbus_uV_per_count = (uint32_t)((LSB_NUM_uV * FEEDER_VBUS_DIVIDER + LSB_DEN / 2u) / LSB_DEN),
    .current_uA_per_count = (uint32_t)((LSB_NUM_uV * 1000000u +
                                        (uint64_t)LSB_DEN * FEEDER_SHUNT_uOHM * FEEDER_ISENSE_GAIN / 2u) /
                                       ((uint64_t)LSB_DEN * FEEDER_SHUNT_uOHM * FEEDER_ISENSE_GAIN)),
    .current_zero_count = LSB_DEN / 2u,
};

const hal_adc_scale *hal_adc_scales(void)
{
    return &scales;
}

static hal_pwm_duty last_duty;
static bool enabled;

void hal_pwm_write(const hal_pwm_duty *d)
{
    last_duty = *d;
}

bool hal_pwm_enable(bool on)
{
    enabled = on && Frama_C_nondet(0, 1);
    return enabled == on;
}

bool hal_pwm_enabled(void)
{
    return enabled;
}

bool hal_pwm_break_latched(void)
{
    return Frama_C_nondet(0, 1);
}

bool hal_pwm_break_clear(void)
{
    return Frama_C_nondet(0, 1);
}

uint32_t hal_irq_save(void)
{
    return 0;
}

void hal_irq_restore(uint32_t saved)
{
    (void)saved;
}

/* config_store.c (cfg_init) is not on the tick path: cfg_set is used. */
int cfg_store_load(uint32_t *words, uint32_t n_words)
{
    (void)words;
    (void)n_words;
    return -1;
}

/* fixed.h's fx_recip_seed: gcc's count of leading zeros (one CLZ on the
 * Cortex-M4), as code: Frama-C's own specification of the builtin has no
 * bound on its result. x > 0 there. */
/*@ requires x > 0;
    ensures 0 <= \result <= 31;
    assigns \result \from x;
*/
int __builtin_clz(unsigned int x)
{
    int n = 0;
    /*@ loop unroll 32; */
    while (!(x & 0x80000000u)) {
        x <<= 1;
        n++;
    }
    return n;
}

/* firmware/base/assert.h: a failed precondition must be unreachable
 * (EVA reports the assertion below as an alarm if a call can be reached). */
void fw_assert_failed(const char *file, unsigned line)
{
    (void)file;
    (void)line;
    /*@ assert fw_assert_unreachable: \false; */
    while (1) {
    }
}
