/* hal_adc.c - hal_adc.h: the samples of the current period and the
 * board's scales.
 *
 * Sequence (hal_tick.c): JDR1 = current, JDR2 = motion, JDR3 = bus
 * voltage, JDR4 = current again; the reported current is the mean of the
 * two, taken at the same mean instant as the other two samples. */
#include "board_config.h"
#include "feeder.h"
#include "hal_adc.h"

static volatile uint16_t motion, vbus, current;

void feeder_adc_capture(const stm32f4_adc_regs *adc)
{
    uint32_t i1 = reg_rd(&adc->JDR[0]) & 0xFFFu;
    motion = (uint16_t)(reg_rd(&adc->JDR[1]) & 0xFFFu);
    vbus = (uint16_t)(reg_rd(&adc->JDR[2]) & 0xFFFu);
    uint32_t i2 = reg_rd(&adc->JDR[3]) & 0xFFFu;
    current = (uint16_t)((i1 + i2 + 1u) >> 1);
}

void hal_adc_read(hal_adc_sample *s)
{
    s->motion = motion;
    s->vbus = vbus;
    s->current = current;
}

/* One LSB is VREF / 4096 (12 bits). Bus: through a 1/101 divider.
 * Current: a 0.1 ohm shunt and a gain-10 amplifier, 1 V per A, centred at
 * VREF / 2 for bidirectional current. Computed at compile time. */
#define LSB_NUM_uV ((uint64_t)FEEDER_VREF_uV)
#define LSB_DEN    4096u

static const hal_adc_scale scales = {
    .vbus_uV_per_count =
        (uint32_t)((LSB_NUM_uV * FEEDER_VBUS_DIVIDER + LSB_DEN / 2u) / LSB_DEN),
    .current_uA_per_count =
        (uint32_t)((LSB_NUM_uV * 1000000u + (uint64_t)LSB_DEN * FEEDER_SHUNT_uOHM * FEEDER_ISENSE_GAIN / 2u)
                   / ((uint64_t)LSB_DEN * FEEDER_SHUNT_uOHM * FEEDER_ISENSE_GAIN)),
    .current_zero_count = LSB_DEN / 2u,
};

const hal_adc_scale *hal_adc_scales(void)
{
    return &scales;
}
