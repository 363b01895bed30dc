/* supervisor.h - the drive's state machine as BACKGROUND sees it: the
 * commands the CAN protocol (protocol.c) and the closed loop call, their
 * validation, the setpoint, the identification sweep's hold on the drive,
 * the 1 ms adjusters (the motion limit, the resonance guard's clamp, the
 * closed loop's amplitude) and the status snapshot.
 *
 * Each command validates first: a rejected command changes nothing and
 * returns the reason. It then commits through one of tick.h's commands,
 * which read again, with the tick masked, what decides it. The tick's own
 * transitions (a fault, the end of a ramp or a stop) are the guard's
 * (firmware/tick/guard.h).
 *
 * States (base/status.h's sup_state):
 *   IDLE      outputs off (gate drivers disabled), drive at zero
 *   RAMPING   outputs on, voltage and/or frequency moving to the setpoint
 *   RUNNING   outputs on, at the setpoint
 *   STOPPING  outputs on, voltage ramping to zero; then IDLE
 *   FAULT     outputs off at once, latched until sup_clear_faults()
 *
 * All BACKGROUND (they divide), unless marked. */
#ifndef FW_SUPERVISOR_H
#define FW_SUPERVISOR_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_adc.h"
#include "firmware/base/status.h"

typedef struct {
    sup_state state;
    uint16_t faults;     /* SUP_FAULT_* | SUP_FLAG_* */
    uint16_t voltage_dV; /* applied (ramped) amplitude, 0.1 V */
    uint32_t freq_cHz;   /* applied (ramped) frequency, 0.01 Hz */
    uint16_t target_voltage_dV;
    uint32_t target_freq_cHz;
    int32_t amplitude_cum;    /* observer's platform amplitude (beam normal), 0.01 um; 0 with the outputs off */
    int32_t speed_cmm_s;      /* estimated part speed, 0.01 mm/s (signed); 0 with the outputs off */
    int32_t distance_um;      /* estimated distance moved since start, um */
    uint8_t part_stage;       /* transport.h: TRANSPORT_STICK/FLIGHT/IMPACT */
    uint16_t throw_number_q8; /* Gamma in Q8.8 */
    bool model_only;          /* the estimate runs on the model alone: no sensor
                                    configured, or SUP_FLAG_SENSOR_FAULT */
} sup_status;

/* BACKGROUND. Sets the drive setpoint: amplitude voltage_dV (0.1 V,
 * 0..Vmax), frequency freq_cHz (0.01 Hz, within [f_min, f_max] and below
 * the resonance guard), reached over ramp_ms (0 = as fast as the slew
 * limits allow; the slew limits always cap it). Allowed in every state but
 * FAULT; while running, the drive ramps from where it is to the new
 * setpoint over ramp_ms. The setpoint in effect sent again (the
 * keep-alive) changes nothing: a ramp in progress goes on as programmed. */
fw_status sup_set_drive(uint32_t voltage_dV, uint32_t freq_cHz, uint32_t ramp_ms);

/* BACKGROUND. run: ramp up to the setpoint (from IDLE or STOPPING; needs a
 * setpoint, no active fault input and a settled bus reciprocal, else
 * FW_FAULT_ACTIVE) or ramp down at the amplitude slew limit and stop
 * (from RAMPING/RUNNING; in IDLE/STOPPING it is accepted and does
 * nothing).
 *
 * Every command below checks and commits atomically: what decides the
 * answer is read again inside its hal_irq_save() section, so a tick that
 * latches a fault between a command's first checks and its commit is never
 * overwritten (the work that divides is done before the section). */
fw_status sup_enable(bool run);

/* BACKGROUND. Clears the latched faults and flags if no fault input is
 * active any more (then FAULT -> IDLE). */
fw_status sup_clear_faults(void);

/* BACKGROUND. Ramps down and stops as for sup_enable(false), and raises
 * SUP_FLAG_CMD_TIMEOUT (the protocol calls it on a command timeout). */
void sup_command_timeout(void);

/* BACKGROUND: sets or clears a flag the supervisor does not own itself
 * (SUP_FLAG_CAN_BUS_OFF, SUP_FLAG_CONFIG_RESET, SUP_FLAG_RESET_FAULT). */
void sup_set_flag(uint16_t flag, bool on);

/* BACKGROUND (approach_poll): while on, Status carries the table's speed
 * (the motion from rest, the likelier one) instead of the estimated
 * part's: after a change out of a long bounce, where which motion the
 * part kept is undetermined (approach.h). */
void sup_report_table(bool on);

/* BACKGROUND, every millisecond (app_poll): the motion limit. The
 * platform amplitude A (0.01 um) against the limit L =
 * min(amp_max_cum, accel_max_m_s2 / (2 pi f)^2), f the applied frequency.
 * A is what the accelerometer measures (the lock-in's fundamental over
 * (2 pi f)^2) when it is on (sensor_mode 1), else the observer's model
 * amplitude (which does not see a plant that differs from the model).
 * The first time A passes L the amplitude target is cut to
 * applied * L / A (SUP_FLAG_MOTION_LIMIT), then moved by 1/16 of the
 * relative error per ms so the amplitude holds at L; once the target is
 * back at the setpoint the flag drops. Beyond 1.15 L:
 * SUP_FAULT_OVERTRAVEL, outputs off (latching). */
void sup_motion_check(void);

/* Any context: a consistent snapshot. */
void sup_get_status(sup_status *s);

/* BACKGROUND: the setpoint the drive runs to (or would, once started): its
 * amplitude (0.1 V) and frequency (0.01 Hz); false if there is none yet
 * (the user's during a sweep). */
bool sup_setpoint(uint32_t *voltage_dV, uint32_t *freq_cHz);

/* ---- the configuration's hook (config.h) ---- */

/* BACKGROUND: may parameter index take value now? (Vmax, f_min, f_max and
 * the guard must keep admitting the present setpoint.) */
fw_status sup_config_allowed(uint32_t index, int32_t value);

/* ---- for the closed loop (regulator.c) and the tracked guard ---- */

/* BACKGROUND, in RAMPING/RUNNING only (else FW_WRONG_STATE): the
 * amplitude target amp (2^-10 mV, clamped to 0..Vmax), reached at the
 * amplitude slew limit; the setpoint becomes it (rounded up to 0.1 V). The
 * frequency and its ramp are left alone. While the motion limit caps the
 * drive it keeps the target (the setpoint still moves). */
fw_status sup_regulate_amp(int32_t amp);

/* BACKGROUND, every ms: the running drive's frequency target clamped to
 * below res_guard_permille of the guard's resonance (sup_hooks: the
 * tracked resonance when valid): a drive above it moves down at the
 * frequency slew limit, a ramp still below it keeps its rate and ends
 * there; back up towards the setpoint should the guard rise again.
 * Returns true if the setpoint's frequency is at or beyond that guard
 * (the drive is held below it). */
bool sup_guard_limit(void);

/* ---- the track control's gate (track_control.c) ----
 *
 * The track control never touches the setpoint: it gates the amplitude
 * the drive runs at. The drive's amplitude is the setpoint's (SetDrive's,
 * the closed loop's last, a recipe's) times permille / 1000: 1000 passes
 * it, 0 holds the drive at zero amplitude with the bridge on (the state
 * stays RAMPING/RUNNING, the setpoint and the closed loop's mode are
 * kept; the platform and the parts stand still). A change ramps the
 * running drive at the amplitude slew limit; SetDrive, Enable and the
 * motion limit's way back up all use the gated amplitude; the closed loop
 * does not regulate while gated (sup_regulate_amp: wrong-state) and takes
 * over again from the applied amplitude when the gate opens. The sweep is
 * never gated. A stop, a fault or the command timeout act as ever: the
 * gate does not start a stopped drive. */

/* BACKGROUND. permille 0..1000 (asserted). */
void sup_track_gate(uint32_t permille);

/* BACKGROUND: the gate is below 1000 (the track holds the drive). */
bool sup_track_gated(void);

/* ---- wiring (app.c) ---- */

/* What the supervisor needs from modules above it, registered by the
 * composition root (firmware/app.c). */
typedef struct {
    /* BACKGROUND: the resonance the guard protects, 0.01 Hz
     * (resonance_guard_cHz: the tracked one when valid, else the active
     * coefficient set's) */
    uint32_t (*guard_cHz)(void);
} sup_hooks;

/* INIT, after cfg_init() and tick_init(): no setpoint, no sweep; h
 * (non-NULL, and its functions) kept. */
void sup_init(const sup_hooks *h);

/* BACKGROUND: command timeouts since sup_init (sup_command_timeout). */
uint32_t sup_timeouts(void);

/* ---- the identification sweep's drive (sweep.c) ----
 *
 * The sweep drives the beam through the supervisor's own path (the same
 * ramps, states, fault checks, motion limit and command timeout), with one
 * difference: its frequency may cross the resonance guard and f_max, which
 * protect the beam at operating voltages; the sweep's voltage is capped at
 * CFG_SWEEP_VMAX_DV instead (default 40 V, at most 100 V: at 40 V the
 * nominal beam reaches 16 um at its resonance, a sixth of the motion
 * limit). While the sweep holds the drive, SetDrive and Enable(run) are
 * refused (wrong-state); Enable(stop), a fault, the motion limit's trip and
 * the command timeout act as always, and the sweep sees them. The user's
 * setpoint is kept aside and back when the sweep ends. */

/* BACKGROUND. From IDLE only (else FW_WRONG_STATE; a fault:
 * FW_FAULT_ACTIVE): ramps up to v_dV (0.1 V, 1..CFG_SWEEP_VMAX_DV) at
 * f_cHz (CFG_FMIN_CHZ..SUP_SWEEP_FMAX_CHZ), at the slew limits. */
#define SUP_SWEEP_FMAX_CHZ 65535u
fw_status sup_sweep_begin(uint32_t v_dV, uint32_t f_cHz);

/* BACKGROUND. The next sweep frequency (same range), reached at the
 * frequency slew limit; only while the sweep drives (RAMPING/RUNNING), else
 * FW_WRONG_STATE. */
fw_status sup_sweep_step(uint32_t f_cHz);

/* BACKGROUND. The sweep lets go of the drive: a drive still on ramps down
 * at the slew limit (STOPPING, then IDLE); the user's setpoint is back.
 * Harmless when no sweep holds the drive. */
void sup_sweep_end(void);

/* Any: a sweep holds the drive. */
bool sup_sweeping(void);

/* BACKGROUND: the platform amplitude the accelerometer measures, 0.01 um,
 * from the lock-in's second-stage phasor (observer_state dm[1]) at the
 * drive frequency f_cHz: |dm| * 773020 / f_cHz^2 (saturates). The motion
 * limit's and the closed loop's measure (regulator.c). */
uint32_t sup_measured_amp_cum(int32_t dm_s, int32_t dm_c, uint32_t f_cHz);

#endif
