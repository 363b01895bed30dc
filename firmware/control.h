/* control.h - the control loop's state and its tick.
 *
 * control_tick() (app.h) runs, in this order: supervisor checks (a fault
 * turns the outputs off before anything else), drive, observer, estimator,
 * duty output. The state lives in one control_ctx, shared by the tick
 * (which owns the ramps and estimates) and the supervisor's commands in
 * BACKGROUND (which set targets inside a hal_irq_save section). */
#ifndef FW_CONTROL_H
#define FW_CONTROL_H

#include <stdbool.h>
#include <stdint.h>

#include "coeffs.h"
#include "drive.h"
#include "observer.h"
#include "transport.h"

typedef struct {
    const fw_coeffs *c;
    drive_state drive;
    observer_state obs;
    transport_state est;
    uint32_t ticks;
    bool outputs_on;            /* the bridge is driven (else 0 V is applied) */
    /* accelerometer: a (LSB_A) = ((counts * 100 - offset) * sens_k) >> 16 */
    bool sensor_on;
    int32_t sens_offset_cc;     /* 0.01 count */
    int32_t sens_k;
    bool sensor_at_rail;
    /* the lock-in's input: the sum of the samples since its last update,
     * and whether all of them were usable */
    int32_t meas_sum;
    bool meas_sum_ok;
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

#endif
