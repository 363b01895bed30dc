/* regulator.h - the closed loop: hold a part speed (SetSpeed) or a platform
 * amplitude (SetAmplitude) by regulating the drive voltage.
 *
 * Speed -> amplitude. The settled speed is v = v_ref Phi(Gamma^2) f_ref / f
 * (transport.h); the speed table phi[] (coeffs.h) is inverted by a binary
 * search over its strictly increasing prefix (from Gamma = 1, lift-off,
 * where Phi = 0) and linear interpolation, then A^2 = Gamma^2 / kw(f)
 * (transport.c's factor) gives the amplitude at the drive frequency. A
 * speed of 0 (below lift-off nothing moves) or above the prefix's top is
 * impossible at that frequency: refused (out-of-range), as is an amplitude
 * beyond the motion limit (amp_max_cum). Error of the inversion: the
 * table's linear interpolation (the same the estimator uses, so the loop
 * and the estimate agree) and Q16 in Gamma^2 (2e-5).
 *
 * Amplitude -> voltage. The loop holds the amplitude the accelerometer
 * measures (the lock-in's fundamental over (2 pi f)^2, as the motion limit
 * uses): that is the real platform's whatever the model says, so the loop
 * holds the true speed on a feeder that differs from the model (the part
 * model, Phi, is the feeder's own geometry). Every ms (BACKGROUND):
 *   v* = V_lockin * A_set / A_meas   (the voltage that would give A_set at
 *                                     the gain measured now: V_lockin is the
 *                                     command through the lock-in's filters,
 *                                     so the ratio is the plant's gain)
 *   I  += (v* - I) / 16               (the integral: the loop's state)
 *   v   = I + (v* - I) / 4            (plus a proportional part)
 * i.e. a PI normalised by the measured gain (v* - I is the amplitude
 * error times the gain's inverse; loop time constant ~16 ms, against the
 * beam's ~10 ms and the lock-in's ~13 ms), in 2^-10 mV (drive.h). A step
 * of the plant's gain is recovered in ~0.2 s; a drift of 5 % stiffness over
 * 2 s costs 1..1.5 % of speed (tests/firmware/test_regulator.c). Below 10 % of A_set (start-up: no gain measured
 * yet) the voltage rises at the slew limit. Anti-windup: v never leaves
 * [0, Vmax] and never runs more than 2 ms of slew ahead of the applied
 * voltage (I and v alike); the integral is frozen upwards while the
 * motion limit caps the drive. `saturated` when the amplitude stays more than 1 % below A_set for
 * 50 ms with v at Vmax or the motion limit capping.
 *
 * Needs the accelerometer (sensor_mode 1, no sensor flag): refused
 * (wrong-state) without it. Should the sensor fail mid-run (sensor-range
 * or sensor-fault), the loop drops to open loop and holds the voltage it
 * had (flag REG_FLAG_SENSOR_FALLBACK, until the next SetSpeed/SetAmplitude/
 * SetDrive); so does a sensor that shows under a quarter of the model's
 * amplitude at 40 V or more for 20 ms (dead or disconnected: the loop would
 * otherwise drive to Vmax). SetDrive returns to open loop (regulator_stop); so does the
 * drive going to STOPPING, IDLE or FAULT after it ran, and a frequency
 * setpoint the loop did not set (another caller of sup_set_drive: a sweep).
 *
 * The guard (every ms, here too): sup_guard_limit() clamps the running
 * drive's frequency target below the guard of the tracked resonance
 * (resonance.h) and REG_FLAG_GUARD_LIMITED says so.
 *
 * While the track control holds the drive (sup_track_gated) the loop waits,
 * its mode and setpoint kept, and takes over again from the amplitude
 * applied then.
 *
 * Calling contexts: all BACKGROUND (protocol.c, app.c). */
#ifndef FW_REGULATOR_H
#define FW_REGULATOR_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/app/supervisor.h"
#include "firmware/tick/tick.h"

typedef enum { REG_OPEN_LOOP = 0, REG_SPEED = 1, REG_AMPLITUDE = 2 } reg_mode;

#define REG_FLAG_SATURATED       0x01u /* setpoint not reachable within Vmax / the motion limit */
#define REG_FLAG_GUARD_LIMITED   0x02u /* frequency target clamped at the tracked resonance's guard */
#define REG_FLAG_SENSOR_FALLBACK 0x04u /* the sensor failed while regulating: open loop, voltage held */
#define REG_FLAG_TRACKED_VALID   0x08u /* the tracked resonance is valid (resonance.h) */
#define REG_FLAG_MODEL_DISAGREES 0x10u /* the loop reached the model envelope's edge: sensor and model disagree */
#define REG_FLAG_PLANT_CHANGED   0x20u /* the tracked resonance moved from the set's: commission again */

/* reg_status.measured_cum: no amplitude measured (no sensor, or the
 * outputs off: no drive frequency the lock-in could measure at) */
#define REG_MEAS_NONE UINT32_MAX

typedef struct {
    reg_mode mode;
    uint8_t flags;          /* REG_FLAG_* */
    uint32_t setpoint;      /* 0.01 mm/s (speed) or 0.01 um (amplitude); 0 in open loop */
    uint32_t target_cum;    /* the amplitude held, 0.01 um */
    uint32_t measured_cum;  /* the accelerometer's amplitude, 0.01 um; REG_MEAS_NONE: not available */
    uint32_t resonance_cHz; /* the tracked resonance (valid or not), else the set's */
} reg_status;

/* BACKGROUND. Pure: the platform amplitude (0.01 um) that moves the part at
 * speed_cmm_s at f_cHz; false if impossible (0, or beyond the table). */
bool regulator_amp_for_speed(const fw_coeffs *c, uint32_t speed_cmm_s, uint32_t f_cHz, uint32_t *amp_cum);

/* BACKGROUND (divides). Pure: the settled part speed (0.01 mm/s, >= 0)
 * at platform amplitude a_cum (0.01 um) and f_cHz by the set's speed table
 * (the estimator's Phi, without its filter and the bouncing part's own
 * speed); 0 below lift-off. The inverse of regulator_amp_for_speed. */
uint32_t regulator_speed_for_amp(const fw_coeffs *c, uint32_t a_cum, uint32_t f_cHz);

/* BACKGROUND (divides). The voltage (2^-10 mV, drive.h) the active set's
 * model c gives for a platform amplitude a_cum (0.01 um, as the
 * accelerometer measures it) at f_cHz: A (2 pi f)^2 / |H(f)| (H the set's
 * tabulated response, observer_response_at), |H| taken at f * res_set /
 * res_tracked once the tracked resonance has moved (REG_FLAG_PLANT_CHANGED:
 * the tracked model). 0 if none (f below 1 Hz, A 0, H 0); saturates. */
int32_t regulator_model_amp(const fw_coeffs *c, uint32_t a_cum, uint32_t f_cHz);

/* BACKGROUND. Start or change a closed loop. speed 0.01 mm/s / amplitude
 * 0.01 um, f_cHz as SetDrive (f_min..f_max, below the guard), ramp_ms for
 * the frequency (<= 60000). In IDLE it sets the setpoint (SetDrive 0 V at
 * f) for the next Enable; while running the frequency ramps, the voltage is
 * regulated. The same setpoint again is a keep-alive and changes nothing.
 * Refused: FAULT (fault-active), no accelerometer (wrong-state), an
 * impossible speed or an amplitude beyond the motion limit (out-of-range),
 * anything sup_set_drive refuses; then nothing changes. */
fw_status regulator_set_speed(uint32_t speed_cmm_s, uint32_t f_cHz, uint32_t ramp_ms);
fw_status regulator_set_amplitude(uint32_t amp_cum, uint32_t f_cHz, uint32_t ramp_ms);

/* BACKGROUND: a new speed for a running speed loop, as the feed rate's
 * outer loop moves it: the loop goes on (no new way, no new ramp). False
 * (nothing changes) if the loop is not on speed or the speed is impossible
 * at its frequency. */
bool regulator_trim_speed(uint32_t speed_cmm_s);

/* INIT: open loop, nothing set. */
void regulator_init(void);

/* INIT, BACKGROUND: the active coefficient set is now the one of set_id
 * and crc (coeff_set.c, on every install; app_init at boot): what the loop
 * learnt from the old one (the speed table's prefix) goes. */
void regulator_set_changed(uint32_t set_id, uint32_t crc);

/* BACKGROUND: back to open loop (SetDrive). */
void regulator_stop(void);

/* BACKGROUND, every ms (app_poll), after resonance_poll. */
void regulator_poll(void);

/* Any. */
void regulator_get(reg_status *s);

/* BACKGROUND (divides): the part speed to report (0.01 mm/s): the
 * estimator's (st->speed_cmm_s) unless the plant changed
 * (REG_FLAG_PLANT_CHANGED) while the drive runs; then the speed table's
 * at the amplitude the accelerometer measures, or, with the sensor not
 * used, at the tracked model's amplitude for the applied voltage (the
 * estimator's own model is the set's, which the plant is no longer). */
int32_t regulator_reported_speed(const sup_status *st);

#endif
