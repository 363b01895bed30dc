/* tick.h - the control tick, and the one way the rest of the firmware
 * reaches its state.
 *
 * control_tick() runs once per PWM period (TICK): the guard's fault checks
 * first (guard.h: a fault turns the outputs off before anything else), the
 * drive, the accelerometer's front end (sensor_fe.h), the observer, the
 * part-transport estimator, the duty output; slower work in turn, one
 * piece per tick. Its modules are direct calls (link-time optimisation
 * inlines them into control_tick: no indirection in the tick).
 *
 * Everything else runs in BACKGROUND (the main loop) and preempted by the
 * tick. It reads the tick's state only as a consistent snapshot
 * (tick_snapshot) or as single words (tick_count, tick_state, ...), and
 * changes it only through the commands below: each is one section with
 * the tick masked (hal_irq_save), in which what decides the command is
 * read again, so a tick that latches a fault between a command's first
 * checks and its commit is never overwritten. The work that divides is
 * done by the caller before the section (the drive increments, the
 * estimator's factors, the limits in counts); inside, only the steps of a
 * ramp (program_ramp's divisions by the ramp's length, as ever). This
 * header, and the types it includes (coeffs.h, drive.h, observer.h,
 * transport.h: pure functions on BACKGROUND's own copies), is all that
 * code outside firmware/tick/ may include of it.
 *
 * Contexts: INIT (before tick_start), TICK, BACKGROUND, Any. */
#ifndef FW_TICK_H
#define FW_TICK_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/base/status.h"
#include "firmware/tick/coeffs.h"
#include "firmware/tick/drive.h"
#include "firmware/tick/observer.h"
#include "firmware/tick/transport.h"

/* ---- the tick ---- */

/* TICK: the entry the board's PWM-period interrupt calls, once per period.
 * Reads the ADC samples, runs the guard's checks, advances the drive,
 * updates the observer and the estimator, writes the duties. Fixed-point
 * only, no division, bounded, never blocks. */
void control_tick(void);

/* INIT: coefficients c (non-NULL, c->tick_hz > 0) and the board's scales;
 * the drive at rest, IDLE, the guard's windows closed until
 * tick_configure; the main loop must move its heartbeat (tick_main_beat)
 * within main_loop_max ticks (> 0), else the outputs go off for good. */
void tick_init(const fw_coeffs *c, uint32_t main_loop_max);

/* INIT, after tick_init: starts the board's tick at c->tick_hz with
 * control_tick (hal_tick_start). 0, or -1 if the board could not: then
 * nothing supervises the outputs (tick_supervising false). */
int tick_start(void);

/* BACKGROUND, every main-loop pass: while no tick runs (tick_start
 * failed: the board can not run it), the count (tick_count) moves on with
 * the microsecond clock instead, so what is paced in ticks (the Heartbeat,
 * the command timeout, the watchdog's kick) goes on and the board still
 * answers, degraded, with Enable refused; without it the board would go
 * mute and the watchdog, never kicked, reset it again and again. Nothing
 * while the tick runs. */
void tick_idle_clock(void);

/* ---- single words (Any) ---- */

/* Ticks since tick_init whose guard checks ran (wraps after 2^32; at
 * 40 kHz, 29.8 hours). */
uint32_t tick_count(void);

/* The coefficient set the tick runs (tick_init's, or tick_install's). */
const fw_coeffs *tick_coeffs(void);

/* The drive's state now. */
sup_state tick_state(void);

/* The gate drivers are off: IDLE or FAULT. */
bool tick_outputs_off(void);

/* The tick was started (tick_start). */
bool tick_started(void);

/* The tick has seen the main loop miss its bound: outputs off for good,
 * the reset on its way (the main loop stops kicking the watchdog). */
bool tick_main_stalled(void);

/* Something supervises the outputs: started, and the main loop not
 * given up on. Enable and the sweep are refused otherwise. */
bool tick_supervising(void);

/* An accelerometer sample was at an ADC rail in the last lock-in group. */
bool tick_sensor_at_rail(void);

/* ---- BACKGROUND's reads ---- */

/* A consistent copy of what BACKGROUND reads of the tick, taken in one
 * masked section. */
typedef struct {
    sup_state state;
    uint16_t latched, inputs, live; /* guard.h */
    int32_t amp, amp_target;        /* the drive's amplitude and its target, 2^-10 mV */
    uint32_t inc, inc_target;       /* its phase increment and target */
    bool bus_settled;               /* drive_recip_matches against the last bus sample */
    bool outputs_on;
    bool sensor_on;      /* sensor_mode 1 */
    bool sensor_use;     /* its samples correct the observer */
    bool sensor_at_rail; /* in the last lock-in group */
    /* the lock-in's second stage (observer_state dm[1], du[1]) */
    int32_t dm_s, dm_c, du;
    uint32_t ticks;      /* tick_count() */
    uint32_t noise_acc;  /* sensor_fe.h's noise sum (wraps) */
    transport_state est; /* the estimator */
} tick_view;

/* BACKGROUND. */
void tick_snapshot(tick_view *v);

/* BACKGROUND, every main-loop pass: the observer's residual (LSB_A, one
 * word the tick writes) into *r if the accelerometer is on and not at its
 * rail; false (r untouched) otherwise. */
bool tick_residual(int32_t *r);

/* BACKGROUND: the main loop's heartbeat, +1 per pass (after command
 * handling): the tick's evidence that the main loop runs. */
void tick_main_beat(void);

/* ---- BACKGROUND's commands (each one masked section) ---- */

/* The slew limits in the tick's units (drive_limits.h computes them from
 * the configuration): the amplitude's per tick (2^-10 mV) and the phase
 * increment's per tick; a ramp's steps never exceed them. */
typedef struct {
    int64_t amp_max;
    uint64_t inc_max;
} tick_slew;

/* A new setpoint (SetDrive): FW_FAULT_ACTIVE if the drive is in FAULT
 * now; else FW_OK, and a drive that runs (RAMPING, RUNNING) ramps from
 * where it is to amplitude amp (2^-10 mV) and increment inc over ramp_ms
 * (0: at the slew limits; the slew limits always cap it) and is RAMPING,
 * unless same (the setpoint in effect again, the keep-alive: a ramp in
 * progress goes on as programmed). */
fw_status tick_set_drive(bool same, int32_t amp, uint32_t inc, uint32_t ramp_ms, const tick_slew *slew);

/* Start the drive (Enable, or the sweep with idle_only) at amp, inc over
 * ramp_ms. Refused with FW_FAULT_ACTIVE while a fault is latched or its
 * input active, the break latched, the bus reciprocal not settled for the
 * last bus sample, or the bridge can not be enabled. From IDLE the
 * frequency is set at once (zero amplitude), the phase starts at 0 (the
 * drive rises from a zero crossing of the sine with no voltage step, and
 * the same start gives the same drive whatever ran before: a part's
 * motion where it has more than one depends on the phase its drive began
 * at), and est (transport_init's for the frequency, computed by the
 * caller) becomes the estimator, its distance kept; from STOPPING the ramp goes back up. Already RAMPING or
 * RUNNING: FW_OK, nothing changes (idle_only: FW_WRONG_STATE, as for
 * STOPPING). */
fw_status tick_start_drive(int32_t amp, uint32_t inc, uint32_t ramp_ms, const transport_state *est, bool idle_only,
                           const tick_slew *slew);

/* A running drive (RAMPING, RUNNING) ramps down to zero at the slew limit
 * and stops (STOPPING, then IDLE); in any other state nothing changes. */
void tick_stop_drive(const tick_slew *slew);

/* The sweep's next frequency: a running drive ramps to inc at the slew
 * limit, its amplitude target as it is (RAMPING); FW_WRONG_STATE if it
 * does not run. */
fw_status tick_sweep_step(uint32_t inc, const tick_slew *slew);

/* ClearFaults: FW_FAULT_ACTIVE while a fault input other than the break
 * is active (the caller clears the break latch first); else everything
 * latched is cleared, FAULT becomes IDLE, and what was learnt about the
 * sensor starts again (kappa 1, the lock-in's phasors, the rail flag). */
fw_status tick_clear_faults(void);

/* A flag (SUP_FLAG_*, or a latching SUP_FAULT_* bit) raised or cleared
 * in the latched word. */
void tick_set_flag(uint16_t flag, bool on);

/* The motion limit (sup_motion_check), on a drive that is on (RAMPING,
 * RUNNING, STOPPING; else nothing, false): a the judged amplitude and lim
 * the limit (0.01 um, lim >= 1). Beyond lim * trip_permille / 1000: the
 * outputs off, SUP_FAULT_OVERTRAVEL latched, FAULT, *capping 0, true.
 * Else the amplitude target moves under the limit (the first time over:
 * cut to amp * lim / a; then by 1/16 of the relative error; back up
 * towards set, the setpoint's amplitude, once below), at step per tick;
 * *capping (SUP_FLAG_MOTION_LIMIT or 0, BACKGROUND's own flag) says
 * whether the limit acts. */
bool tick_motion_limit(uint32_t a, uint32_t lim, uint32_t trip_permille, int32_t set, int32_t step, uint16_t *capping);

/* The resonance guard (sup_guard_limit), on a running drive (RAMPING,
 * RUNNING) and not in a sweep: a frequency target above inc_lim, or one
 * other than want while limited, becomes want (inc_set, the setpoint's
 * increment, clamped to inc_lim); a drive above inc_lim moves away at
 * inc_max (>= 1) per tick; RUNNING becomes RAMPING. Returns whether the
 * drive is held below the guard: limited, or clamped now; false when not
 * running or sweeping. */
bool tick_guard_clamp(uint32_t inc_lim, uint32_t inc_set, bool limited, uint32_t inc_max, bool sweep);

/* The closed loop's amplitude (sup_regulate_amp): FW_WRONG_STATE unless
 * RAMPING or RUNNING. Unless capping (the motion limit owns the target),
 * a target other than amp becomes amp at step per tick; a change beyond
 * trim (the slew of a millisecond) is a ramp (RAMPING), a smaller one
 * regulation (the state stays). */
fw_status tick_regulate(int32_t amp, int32_t step, int64_t trim, bool capping);

/* What the tick takes from the configuration, in its own units
 * (limits.h computes them; no arithmetic in the tick). */
typedef struct {
    uint32_t vbus_min_counts, vbus_span; /* the bus window [min, min + span], ADC counts */
    uint32_t i_lo, i_span;               /* the current window [lo, lo + span], ADC counts */
    bool sensor_on;                      /* sensor_mode 1 */
    int32_t sensor_offset_cc;            /* its zero, 0.01 count */
    int32_t sensor_drift_cc;             /* the tracked drift (sensor_check.h), 0.01 count */
    int32_t sensor_k;                    /* LSB_A per 0.01 count, Q16 */
} tick_config;

/* A parameter changed. A change of sensor_on forgets what was learnt from
 * the old sensor (as tick_clear_faults does) and clears
 * SUP_FLAG_SENSOR_RANGE. */
void tick_configure(const tick_config *cfg);

/* IDLE only (the caller checks): run the coefficient set c (non-NULL, at
 * the running tick rate), with est (transport_init's for c); the observer
 * and what was learnt about the sensor start again. */
void tick_install(const fw_coeffs *c, const transport_state *est);

/* The accelerometer's tracked drift (0.01 count): the zero the tick
 * subtracts becomes the configured offset plus it (sensor_fe_zero). */
void tick_sensor_drift(int32_t drift_cc);

/* The sensor check's verdict: use (its samples correct the observer) or
 * not, kappa back to 1 either way; restart: the noise measure's sums from
 * zero too (the check starts again). */
void tick_sensor_trust(bool use, bool restart);

/* ---- BACKGROUND's adjusters (computed on a copy, stored masked) ---- */

/* Every millisecond: the estimator's frequency-dependent factors for the
 * drive's frequency now, which it returns (cHz). */
uint32_t tick_adapt_frequency(void);

/* Every millisecond with the sensor on: observer_adapt (observer.h) on a
 * snapshot of the observer at f_cHz; the stage length, and kappa if
 * move_kappa, stored back; the ratio into *r. */
void tick_adapt_kappa(uint32_t f_cHz, bool move_kappa, observer_ratio *r);

#endif
