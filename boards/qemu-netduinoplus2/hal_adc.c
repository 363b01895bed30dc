/* hal_adc.c - hal_adc.h as memory: QEMU's machine has no feeder behind
 * its ADC, so every tick reads the same plausible samples (qemu_board.h):
 * the accelerometer at its zero offset (a flat zero: run the observer on
 * the model alone, sensor_mode 0), the bus at 300 V, no current. The
 * scales are host-sim's (host-sim/hal_sim.c). */
#include "hal_adc.h"

#include "qemu_board.h"

static const hal_adc_scale scales = {
    .vbus_uV_per_count = 100000,     /* 100 mV per count: 409.5 V full scale */
    .current_uA_per_count = 5000,    /* 5 mA per count */
    .current_zero_count = 2048,
};

void hal_adc_read(hal_adc_sample *s)
{
    s->motion = QEMU_ADC_MOTION;
    s->vbus = QEMU_ADC_VBUS;
    s->current = QEMU_ADC_CURRENT;
}

const hal_adc_scale *hal_adc_scales(void)
{
    return &scales;
}
