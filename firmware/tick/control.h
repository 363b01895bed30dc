/* control.h - the control loop's state and its tick.
 *
 * control_tick() (app.h) runs, in this order: supervisor checks (a fault
 * turns the outputs off before anything else), drive, observer, estimator,
 * duty output. The state lives in one control_ctx, shared by the tick
 * (which owns the ramps and estimates) and the supervisor's commands in
 * BACKGROUND (which set targets inside a hal_irq_save section).
 *
 * Writers (firmware/tick/shared.h for the rules): each field below names the
 * context that writes it. BACKGROUND reads a TICK-written word through
 * shared_load() (one word) or under hal_irq_save() (several words: the
 * drive's ramp, sup_get_status's snapshot); TICK reads BACKGROUND's words
 * as they are, since it preempts BACKGROUND and BACKGROUND writes its
 * multi-word groups under the mask. */
#ifndef FW_CONTROL_H
#define FW_CONTROL_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_adc.h"
#include "firmware/tick/coeffs.h"
#include "firmware/tick/drive.h"
#include "firmware/tick/observer.h"
#include "firmware/app/sensor_check.h"
#include "firmware/tick/transport.h"

typedef struct {
    const fw_coeffs *c;  /* INIT */
    drive_state drive;   /* TICK (phase, ramp); BACKGROUND sets targets under the mask */
    observer_state obs;  /* TICK; BACKGROUND: kappa, demod_shift (app.c, under the mask) */
    transport_state est; /* TICK; BACKGROUND: frequency factors (app.c, under the mask) */
    uint32_t ticks;      /* TICK: ticks whose supervisor checks ran (app_ticks) */
    bool outputs_on;     /* TICK (off), BACKGROUND (on, under the mask): the bridge is driven */
    /* accelerometer: a (LSB_A) = ((counts * 100 - zero) * sens_k) >> 16,
     * zero = the configured offset plus the tracked drift (sensor_check.h);
     * BACKGROUND, under the mask (sup_apply_config) */
    bool sensor_on;
    int32_t sens_offset_cc; /* 0.01 count, configured */
    int32_t sens_k;
    bool sensor_at_rail;   /* TICK */
    bool sensor_use;       /* BACKGROUND (sensor_check.c, under the mask): its samples
                                   correct the observer (false while SUP_FLAG_SENSOR_FAULT) */
    int32_t sens_zero_cc;  /* TICK (slot 3; BACKGROUND in sup_apply_config, under the
                                   mask): the zero in use, 0.01 count */
    sensor_check_state sc; /* TICK: tracker and noise sums; BACKGROUND: the rest
                                   (sensor_check.h) */
    /* the lock-in's input: the sum of the samples since its last update,
     * and whether all of them were usable; TICK only */
    int32_t meas_sum;
    bool meas_sum_ok;
    /* the main loop's liveness, as the tick sees it (app.h) */
    uint32_t main_beat;     /* BACKGROUND: +1 per app_poll pass, after command handling */
    uint32_t beat_seen;     /* TICK: main_beat when it last moved */
    uint32_t beat_deadline; /* TICK: the tick count by which it must move again */
    uint32_t beat_limit;    /* INIT: the bound, in ticks (APP_MAIN_LOOP_MAX_MS) */
    bool main_stalled;      /* TICK: the bound was missed; outputs off for good */
} control_ctx;

/* INIT: coefficients and board scales; the drive starts at rest. */
void control_init(const fw_coeffs *c);

/* BACKGROUND, inside a hal_irq_save() section: forget what was learnt
 * about the motion sensor (the observer's input gain kappa back to 1, the
 * lock-in's phasors, the rail flag). Called when sensor_mode changes or
 * the faults are cleared (supervisor.c). */
void control_sensor_reset(void);

/* The one instance. */
control_ctx *control(void);

/* BACKGROUND, and only while no tick runs (hal_tick_start failed): moves
 * the firmware's clock (app_ticks) on by n ticks, as the tick would have,
 * so that what is paced in ticks (the Heartbeat, the command timeout,
 * the watchdog's kick) goes on without it. */
void control_count_ticks_idle(uint32_t n);

/* BACKGROUND: the accelerometer's zero in use (0.01 count), the configured
 * offset plus the tracked drift (sensor_check.h), kept within the ADC's
 * range (a zero outside it has every reading on one side: no use). Then
 * the tick's measurement, (counts * 100 - zero) * sens_k >> 16 with sens_k
 * at most 40960 * 2^16 / 500 (the least sensor gain), stays below 2^25
 * LSB_A (observer.h's invariant; Frama-C EVA proves it). */
static inline int32_t control_sens_zero(int32_t offset_cc, int32_t drift_cc)
{
    int32_t z = offset_cc + drift_cc;
    return z < 0 ? 0 : z > (int32_t)HAL_ADC_MAX * 100 ? (int32_t)HAL_ADC_MAX * 100 : z;
}

#endif
