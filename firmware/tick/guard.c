/* guard.c - see guard.h. */
#include "firmware/tick/guard.h"

#include "hal/hal_pwm.h"
#include "firmware/base/assert.h"

void guard_init(guard_state *g, uint16_t vbus_counts)
{
    FW_ASSERT(g != 0);
    *g = (guard_state){0};
    g->state = SUP_IDLE;
    g->vbus_counts = vbus_counts;
}

void guard_tick(guard_state *g, const hal_adc_sample *s, drive_state *d, bool *outputs_on)
{
    /* two-sided windows as one unsigned compare each */
    uint32_t in = hal_pwm_break_latched() ? SUP_FAULT_BREAK : 0;
    if ((uint32_t)(s->current - g->i_lo) > g->i_span) {
        in |= SUP_FAULT_OVERCURRENT;
    }
    if ((uint32_t)(s->vbus - g->vbus_min_counts) > g->vbus_span) { /* below wraps to huge */
        in |= s->vbus < g->vbus_min_counts ? SUP_FAULT_BUS_LOW : SUP_FAULT_BUS_HIGH;
    }
    g->inputs = (uint16_t)in;
    g->vbus_counts = s->vbus;
    sup_state st = g->state;
    if (guard_outputs_off(st)) {
        return;
    }
    if (in) {
        hal_pwm_enable(false);
        *outputs_on = false;
        drive_zero(d);
        g->latched |= (uint16_t)in;
        g->state = SUP_FAULT;
    } else if (st == SUP_RAMPING) {
        if (drive_settled(d)) {
            g->state = SUP_RUNNING;
        }
    } else if (st == SUP_STOPPING && d->amp == 0) {
        hal_pwm_enable(false);
        *outputs_on = false;
        g->state = SUP_IDLE;
    }
}
