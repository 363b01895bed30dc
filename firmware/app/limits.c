/* limits.c - see limits.h. */
#include "firmware/app/limits.h"

#include <stdbool.h>

#include "firmware/base/assert.h"
#include "hal/hal_adc.h"
#include "firmware/store/config.h"
#include "firmware/tick/tick.h"

/* Limits in ADC counts, floored: a reading equal to the count is inside. */
typedef struct {
    uint64_t vmin, vmax, ilim;
} limit_counts;

static limit_counts counts_of(int32_t vmin_dV, int32_t vmax_dV, int32_t imax_mA)
{
    const hal_adc_scale *sc = hal_adc_scales();
    limit_counts c;
    c.vmin = (uint64_t)(uint32_t)vmin_dV * 100000u / sc->vbus_uV_per_count;
    c.vmax = (uint64_t)(uint32_t)vmax_dV * 100000u / sc->vbus_uV_per_count;
    c.ilim = (uint64_t)(uint32_t)imax_mA * 1000u / sc->current_uA_per_count;
    return c;
}

/* The largest current window half-width (counts) that keeps both rails
 * outside: zero - ilim >= 1 and zero + ilim <= HAL_ADC_MAX - 1. */
static uint64_t ilim_max(void)
{
    uint32_t z = hal_adc_scales()->current_zero_count;
    uint32_t up = HAL_ADC_MAX - 1u - z, down = z - 1u;
    return up < down ? up : down;
}

fw_status limits_measurable(int32_t vbus_min_dV, int32_t vbus_max_dV, int32_t imax_mA)
{
    if (vbus_min_dV < 0 || vbus_max_dV < 0 || imax_mA < 0) {
        return FW_OUT_OF_RANGE;
    }
    limit_counts c = counts_of(vbus_min_dV, vbus_max_dV, imax_mA);
    /* bus: 0 counts must read as under-voltage, 4095 as over-voltage */
    if (c.vmin < 1u || c.vmax > HAL_ADC_MAX - 1u) {
        return FW_OUT_OF_RANGE;
    }
    if (c.ilim > ilim_max()) {
        return FW_OUT_OF_RANGE;
    }
    return FW_OK;
}

fw_status limits_valid(const int32_t *v)
{
    /* a limit the ADC can not measure would never trip at the rail */
    return limits_measurable(v[CFG_VBUS_MIN_DV], v[CFG_VBUS_MAX_DV], v[CFG_IMAX_MA]);
}

void limits_apply(int32_t drift_cc)
{
    const hal_adc_scale *sc = hal_adc_scales();
    limit_counts c = counts_of(cfg_get(CFG_VBUS_MIN_DV), cfg_get(CFG_VBUS_MAX_DV), cfg_get(CFG_IMAX_MA));
    /* config.c admits only measurable limits (limits_valid); should one
     * slip through, it is pulled inside the range, never onto the rail,
     * so a reading at the rail still trips */
    if (c.vmin < 1u) {
        c.vmin = 1u;
    }
    if (c.vmax > HAL_ADC_MAX - 1u) {
        c.vmax = HAL_ADC_MAX - 1u;
    }
    if (c.ilim > ilim_max()) {
        c.ilim = ilim_max();
    }
    int32_t gain = cfg_get(CFG_SENSOR_GAIN); /* 0.001 count per (m/s^2) */
    FW_ASSERT(gain >= 500);                  /* the row's least: the tick's measurement bound (sensor_fe.h) */
    tick_config t = {
        .vbus_min_counts = (uint32_t)c.vmin,
        .vbus_span = (uint32_t)(c.vmax > c.vmin ? c.vmax - c.vmin : 0),
        .i_lo = (uint32_t)sc->current_zero_count - (uint32_t)c.ilim,
        .i_span = 2u * (uint32_t)c.ilim,
        .sensor_on = cfg_get(CFG_SENSOR_MODE) == 1,
        .sensor_offset_cc = cfg_get(CFG_SENSOR_OFFSET),
        .sensor_drift_cc = drift_cc,
        /* LSB_A per 0.01 count: 2^12 / (gain / 1000) / 100, in Q16 */
        .sensor_k = (int32_t)(((uint64_t)40960u << 16) / (uint32_t)gain),
    };
    tick_configure(&t);
}
