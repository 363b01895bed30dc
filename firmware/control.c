/* control.c - see control.h and app.h (control_tick). */
#include "control.h"

#include "../hal/hal_adc.h"
#include "../hal/hal_pwm.h"
#include "app.h"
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
    ctl.ticks++;
    sup_tick(&s);

    hal_pwm_duty duty;
    drive_tick(&ctl.drive, ctl.c, s.vbus, &duty);
    int32_t u = ctl.outputs_on ? ctl.drive.v_mV : 0;
    int32_t uq = ctl.outputs_on ? ctl.drive.vq_mV : 0;

    /* accelerometer, in LSB_A */
    int32_t meas = 0;
    ctl.sensor_at_rail = s.motion == 0 || s.motion >= HAL_ADC_MAX;
    bool use = ctl.sensor_on && !ctl.sensor_at_rail;
    if (use)
        meas = (int32_t)((((int64_t)s.motion * 100 - ctl.sens_offset_cc) * ctl.sens_k) >> 16);

    observer_tick(&ctl.obs, ctl.c, u, uq, ctl.drive.sin_q15, ctl.drive.cos_q15, use, meas);
    transport_tick(&ctl.est, ctl.c, ctl.obs.y, ctl.obs.ydot, ctl.obs.accel);
    hal_pwm_write(&duty);
}
