/* control.c - see control.h and app.h (control_tick). */
#include "firmware/tick/control.h"

#include "hal/hal_adc.h"
#include "hal/hal_pwm.h"
#include "firmware/app.h"
#include "firmware/base/deadline.h"
#include "firmware/base/fixed.h"
#include "firmware/tick/shared.h"
#include "firmware/app/supervisor.h"

static control_ctx ctl;

control_ctx *control(void)
{
    return &ctl;
}

void control_init(const fw_coeffs *c)
{
    ctl = (control_ctx){0};
    ctl.c = c;
    /* the reciprocal starts from the bus as read now (0 before the first
     * conversion: then it settles once the bus is measured) */
    hal_adc_sample s;
    hal_adc_read(&s);
    drive_init(&ctl.drive, hal_adc_scales()->vbus_uV_per_count, s.vbus);
    observer_reset(&ctl.obs);
    sensor_check_reset(&ctl.sc);
    transport_init(&ctl.est, c, (uint32_t)c->f_ref_cHz);
}

void control_sensor_reset(void)
{
    observer_state *o = &ctl.obs;
    observer_reset_kappa(o);
    for (int st = 0; st < 2; st++) {
        o->dm[st][0] = o->dm[st][1] = 0;
        o->du[st] = 0;
    }
    o->demod_shift = OBSERVER_DEMOD_SHIFT_MIN;
    ctl.sensor_at_rail = false;
    ctl.meas_sum = 0;
    ctl.meas_sum_ok = false; /* the next lock-in group starts whole */
}

uint32_t app_ticks(void)
{
    return shared_load(&ctl.ticks);
}

void control_count_ticks_idle(uint32_t n)
{
    shared_store(&ctl.ticks, ctl.ticks + n);
}

/* The main loop missed its bound: the bridge off now, and for good (the
 * main loop stops kicking the watchdog once it sees main_stalled, so the
 * board resets; app.c). Rare: kept out of the tick's straight path. */
__attribute__((noinline, cold)) static void main_loop_stalled(void)
{
    hal_pwm_enable(false);
    ctl.outputs_on = false;
    drive_zero(&ctl.drive);
    shared_store_bool(&ctl.main_stalled, true);
}

void control_tick(void)
{
    hal_adc_sample s;
    hal_adc_read(&s);
    /* The main loop kicks the watchdog only when this has moved: the tick
     * ran, and its supervisor checks with it (sup_tick runs on every tick,
     * and BACKGROUND sees the count only once the tick has returned). A
     * plain store: one aligned word (shared.h), read by app_ticks(). */
    uint32_t k = ++ctl.ticks;
    sup_tick(&s);

    hal_pwm_duty duty;
    drive_tick(&ctl.drive, ctl.c, &duty);

    /* accelerometer, in LSB_A */
    int32_t meas = 0;
    bool rail = s.motion == 0 || s.motion >= HAL_ADC_MAX;
    bool use = ctl.sensor_on && !rail;
    if (use) {
        meas = (int32_t)(fx_mul64((int32_t)s.motion * 100 - ctl.sens_zero_cc, ctl.sens_k) >> 16);
    }

    /* the lock-in and the sensor check see every usable sample; the
     * observer's states only a trusted sensor's (observer.h e_mask) */
    observer_tick(&ctl.obs, ctl.c, &ctl.drive, ctl.outputs_on, use, meas);
    ctl.meas_sum += meas;
    ctl.meas_sum_ok &= use;
    /* the part on the observer's platform; a drive cycle begins where the phase wrapped */
    transport_part_tick(&ctl.est, ctl.c, ctl.obs.y, ctl.obs.ydot, ctl.obs.accel, ctl.drive.phase < ctl.drive.inc);

    /* Slower work in turn, one piece per tick: each piece's filters are
     * scaled for its rate (a quarter of the tick's). The sensor check's
     * noise measure (sensor_check.h) sits in slot 1, where the Cortex-M4
     * budget has room; its zero tracker runs in BACKGROUND. */
    switch (k & 3u) {
    case 0:
        if (ctl.meas_sum_ok) { /* a group with a sample at the rail is skipped */
            observer_lockin(&ctl.obs, &ctl.drive, ctl.outputs_on, ctl.meas_sum);
        }
        ctl.meas_sum = 0;
        ctl.meas_sum_ok = true;
        ctl.sensor_at_rail = ctl.sensor_on && rail;
        break;
    case 1:
        observer_lockin_out(&ctl.obs);
        transport_gamma_tick(&ctl.est, ctl.obs.y, ctl.obs.ydot);
        sensor_check_noise_tick(&ctl.sc, ctl.obs.innovation);
        break;
    case 2: {
        transport_speed_tick(&ctl.est, ctl.c);
        sup_slow_tick(); /* here, not with the bus: slot 3 is the fullest */
        /* the main loop's heartbeat must move within beat_limit ticks */
        uint32_t beat = shared_load(&ctl.main_beat);
        if (beat != ctl.beat_seen) {
            ctl.beat_seen = beat;
            ctl.beat_deadline = k + ctl.beat_limit;
        } else if (deadline_reached(k, ctl.beat_deadline)) {
            main_loop_stalled();
        }
        break;
    }
    default:
        drive_bus_tick(&ctl.drive, s.vbus);
        break;
    }
    hal_pwm_write(&duty);
}
