/* control.c - see control.h and app.h (control_tick). */
#include "control.h"

#include "../hal/hal_adc.h"
#include "../hal/hal_pwm.h"
#include "app.h"
#include "fixed.h"
#include "supervisor.h"

/* The bus voltage the reciprocal tracker starts from (mV); it converges
 * within a few ticks from anywhere within a factor two of the real bus. */
#define VBUS_NOMINAL_MV 300000

static control_ctx ctl;

control_ctx *control(void)
{
    return &ctl;
}

void control_init(const fw_coeffs *c)
{
    ctl = (control_ctx){0};
    ctl.c = c;
    drive_init(&ctl.drive, hal_adc_scales()->vbus_uV_per_count, VBUS_NOMINAL_MV);
    observer_reset(&ctl.obs);
    sensor_check_reset(&ctl.sc);
    transport_init(&ctl.est, c, (uint32_t)c->f_ref_cHz);
}

uint32_t app_ticks(void)
{
    return ctl.ticks;
}

void control_tick(void)
{
    hal_adc_sample s;
    hal_adc_read(&s);
    uint32_t k = ++ctl.ticks;
    sup_tick(&s);

    hal_pwm_duty duty;
    drive_tick(&ctl.drive, ctl.c, &duty);

    /* accelerometer, in LSB_A */
    int32_t meas = 0;
    bool rail = s.motion == 0 || s.motion >= HAL_ADC_MAX;
    bool use = ctl.sensor_on && !rail;
    if (use)
        meas = (int32_t)(fx_mul64((int32_t)s.motion * 100 - ctl.sens_zero_cc, ctl.sens_k) >> 16);

    /* the lock-in and the sensor check see every usable sample; the
     * observer only a trusted sensor's */
    observer_tick(&ctl.obs, ctl.c, &ctl.drive, ctl.outputs_on, use && ctl.sensor_use, meas);
    ctl.meas_sum += meas;
    ctl.meas_sum_ok &= use;
    transport_stage_tick(&ctl.est, ctl.c, ctl.obs.accel);

    /* Slower work in turn, one piece per tick: each piece's filters are
     * scaled for its rate (a quarter of the tick's). The sensor check's
     * pieces (sensor_check.h) sit where the Cortex-M4 budget has room:
     * the noise measure in slot 2, the zero tracker in slot 3. */
    switch (k & 3u) {
    case 0:
        if (ctl.meas_sum_ok) /* a group with a sample at the rail is skipped */
            observer_lockin(&ctl.obs, &ctl.drive, ctl.outputs_on, ctl.meas_sum);
        ctl.meas_sum = 0;
        ctl.meas_sum_ok = true;
        ctl.sensor_at_rail = ctl.sensor_on && rail;
        break;
    case 1:
        observer_lockin_out(&ctl.obs);
        transport_gamma_tick(&ctl.est, ctl.obs.y, ctl.obs.ydot);
        break;
    case 2:
        transport_speed_tick(&ctl.est, ctl.c);
        sensor_check_noise_tick(&ctl.sc, ctl.obs.innovation);
        break;
    default:
        drive_bus_tick(&ctl.drive, s.vbus);
        sup_slow_tick();
        if (ctl.sensor_on)
            ctl.sens_zero_cc = ctl.sens_offset_cc + sensor_check_slow_tick(&ctl.sc, ctl.obs.innovation, ctl.meas_sum_ok);
        break;
    }
    hal_pwm_write(&duty);
}
