/* config_params.h - the configuration's parameters as one table: index
 * (cfg_index, below), name, unit, limits and default. config.c builds its
 * limits from it; host tools that do not link the firmware (feederctl,
 * through host-sim/feederctl/param_names.c) take names and units from the
 * same rows, so the two can not drift apart. A format header (the stored
 * record is the values in index order): no code, nothing else of the
 * firmware needed.
 *
 *   CFG_PARAMS(X) expands X(index, name, unit, min, max, default) per row.
 *
 * Rows are only ever appended, never reordered or removed (a parameter
 * that goes out of use keeps its row): the stored configuration is the
 * values in index order, and a firmware loads a record written by an
 * older one (fewer rows: the new ones get their defaults) or a newer one
 * (more rows: the extra ones are ignored) without losing a value
 * (config.c cfg_init). */
#ifndef FW_CONFIG_PARAMS_H
#define FW_CONFIG_PARAMS_H

/* The parameters' indices (GetParam/SetParam's Index; the stored
 * record's order). */
typedef enum {
    CFG_NODE_ID = 0,        /* 1..63; after save + reset */
    CFG_BITRATE = 1,        /* bit/s: 125000, 250000, 500000, 1000000; after save + reset */
    CFG_HEARTBEAT_MS = 2,   /* Heartbeat period, 10..10000 ms */
    CFG_STATUS_MS = 3,      /* Status period, 0 (off) or 10..10000 ms */
    CFG_CMD_TIMEOUT_MS = 4, /* command timeout, 0 (off) or 50..60000 ms */
    CFG_VMAX_DV = 5,        /* highest amplitude allowed, 0.1 V */
    CFG_FMIN_CHZ = 6,       /* lowest drive frequency, 0.01 Hz */
    CFG_FMAX_CHZ = 7,       /* highest drive frequency, 0.01 Hz */
    CFG_SENSOR_MODE = 8,    /* 0: none (open-loop observer), 1: accelerometer */
    CFG_SENSOR_GAIN = 9,    /* accelerometer gain, 0.001 count per (m/s^2), 500..1000000 */
    CFG_SENSOR_OFFSET = 10, /* accelerometer zero, 0.01 count */
    CFG_SLEW_V_PER_S = 11,  /* amplitude slew limit, V/s */
    CFG_SLEW_HZ_PER_S = 12, /* frequency slew limit, Hz/s */
    CFG_IMAX_MA = 13,       /* bridge current limit (software trip), mA */
    CFG_VBUS_MIN_DV = 14,   /* bus voltage window, 0.1 V */
    CFG_VBUS_MAX_DV = 15,
    CFG_RES_GUARD_PERMILLE = 16, /* frequency must stay below this fraction of the resonance */
    CFG_AMP_MAX_CUM = 17,        /* motion limit: platform amplitude, 0.01 um (sup_motion_check) */
    CFG_ACCEL_MAX = 18,          /* motion limit: platform acceleration amplitude, m/s^2 */
    CFG_SENSOR_NOISE = 19,       /* the accelerometer's noise, 0.01 count rms (sensor_check.h:
                                   a residual far above it is a sensor fault) */
    CFG_SWEEP_VMAX_DV = 20,      /* the identification sweep's highest voltage, 0.1 V (sweep.h) */
    CFG_IO_DEBOUNCE_MS = 21,     /* the digital inputs' debounce time, ms (firmware/app/io.h) */
    CFG_TRACK_MODE = 22,         /* track control: 0 off, 1 one sensor at the track's end, 2 two-sensor level */
    CFG_TRACK_ON_MS = 23,        /* the track full this long: ramp down and stop, ms */
    CFG_TRACK_OFF_MS = 24,       /* the track free this long: ramp up again, ms */
    /* the closed loop's voltage within +- this of the model's (regulator.h) */
    CFG_MODEL_ENVELOPE_PERMILLE = 25,
    CFG_TRACK_LOW_PERMILLE = 26,  /* the fraction of the set point's voltage held while the track is full (0: stop) */
    CFG_HOPPER_ON_MS = 27,        /* the hopper's sensor free this long: the hopper runs, ms */
    CFG_HOPPER_OFF_MS = 28,       /* the hopper's sensor blocked this long: the hopper stops, ms */
    CFG_TRACK_STUCK_MS = 29,      /* a track sensor blocked this long with the drive on: stuck, ms (0 off) */
    CFG_GATE_DIST_DMM = 30,       /* the two gates' distance, 0.1 mm (0: no speed measured) */
    CFG_GATE_TAU_S = 31,          /* the correction's time constant, s */
    CFG_GATE_BOUND_PERMILLE = 32, /* the correction's bound B: k within [1/B, B], 1/1000 */
    CFG_GATE_CORR_E4 = 33,        /* the correction k (the effective transport factor), 1/10000 */
    CFG_RATE_PITCH_DMM = 34,      /* the parts' pitch, 0.1 mm (0: measured at the gates) */
    CFG_COUNT
} cfg_index;

/* sensor_gain_mcount_per_m_s2: at least 0.5 count per m/s^2 (full scale
 * +-4096 m/s^2), so the measured acceleration stays below 2^25 LSB_A, as
 * observer.c needs. bitrate: one of 125k, 250k, 500k, 1M (config.c).
 * imax_mA, vbus_min_dV, vbus_max_dV: the limits below are the widest any
 * board may take; config.c also refuses a value the board's ADC can not
 * measure (sup_limits_measurable), and the defaults in effect are the
 * board's (hal_adc_scales(); the reference board's, 1.5 A and 260..320 V,
 * are repeated here for the host tools).
 * amp_max_cum, accel_max_m_s2: the motion limit (supervisor.h,
 * sup_motion_check): the platform amplitude the observer reports, and that
 * amplitude times (2 pi f)^2, are capped at these and trip (overtravel) 15 %
 * beyond. Defaults: the nominal model (chao2007.ini) at the highest drive
 * the limits allow, 250 V at the resonance guard 313.5 Hz (0.95 of 330 Hz;
 * the default f_max, 310 Hz, gives 73.0 um), gives 79.0 um (feeder-model
 * amplitude --voltage 250 --freq 313.5) and 306 m/s^2; 100 um and
 * 400 m/s^2 leave 27 % and 31 % above that, so normal operation never reaches them, and stay below the 100 um
 * the nominal beam reaches at its resonance at 250 V (the largest motion it
 * is designed for; a feeder 30 % heavier reaches 112 um at 250 V). */
#define CFG_PARAMS(X)                                                                                        \
    X(CFG_NODE_ID, "node_id", "", 1, 63, 1)                                                                  \
    X(CFG_BITRATE, "bitrate", "bit/s", 125000, 1000000, 500000)                                              \
    X(CFG_HEARTBEAT_MS, "heartbeat_ms", "ms", 10, 10000, 100)                                                \
    X(CFG_STATUS_MS, "status_ms", "ms (0 off)", 0, 10000, 20)                                                \
    X(CFG_CMD_TIMEOUT_MS, "cmd_timeout_ms", "ms (0 off)", 0, 60000, 1000)                                    \
    X(CFG_VMAX_DV, "vmax_dV", "0.1 V", 0, 3000, 2500)                                                        \
    X(CFG_FMIN_CHZ, "fmin_cHz", "0.01 Hz", 100, 50000, 6000)                                                 \
    X(CFG_FMAX_CHZ, "fmax_cHz", "0.01 Hz", 100, 50000, 31000)                                                \
    X(CFG_SENSOR_MODE, "sensor_mode", "0 none, 1 accelerometer", 0, 1, 1)                                    \
    X(CFG_SENSOR_GAIN, "sensor_gain_mcount_per_m_s2", "0.001 count per m/s^2", 500, 1000000, 4000)           \
    X(CFG_SENSOR_OFFSET, "sensor_offset_ccount", "0.01 count", 0, 409500, 204800)                            \
    X(CFG_SLEW_V_PER_S, "slew_V_per_s", "V/s", 1, 100000, 1000)                                              \
    X(CFG_SLEW_HZ_PER_S, "slew_Hz_per_s", "Hz/s", 1, 10000, 200)                                             \
    X(CFG_IMAX_MA, "imax_mA", "mA", 10, 20000, 1500)                                                         \
    X(CFG_VBUS_MIN_DV, "vbus_min_dV", "0.1 V", 0, 4000, 2600)                                                \
    X(CFG_VBUS_MAX_DV, "vbus_max_dV", "0.1 V", 0, 4000, 3200)                                                \
    X(CFG_RES_GUARD_PERMILLE, "res_guard_permille", "1/1000 of the resonance", 500, 990, 950)                \
    X(CFG_AMP_MAX_CUM, "amp_max_cum", "0.01 um", 100, 50000, 10000)                                          \
    X(CFG_ACCEL_MAX, "accel_max_m_s2", "m/s^2", 10, 5000, 400)                                               \
    X(CFG_SENSOR_NOISE, "sensor_noise_ccount", "0.01 count rms", 10, 100000, 150)                            \
    X(CFG_SWEEP_VMAX_DV, "sweep_vmax_dV", "0.1 V", 10, 1000, 400)                                            \
    X(CFG_IO_DEBOUNCE_MS, "io_debounce_ms", "ms", 0, 100, 5)                                                 \
    X(CFG_TRACK_MODE, "track_mode", "0 off, 1 end sensor, 2 level", 0, 2, 0)                                 \
    X(CFG_TRACK_ON_MS, "track_on_ms", "ms", 10, 60000, 1000)                                                 \
    X(CFG_TRACK_OFF_MS, "track_off_ms", "ms", 10, 60000, 1000)                                               \
    X(CFG_MODEL_ENVELOPE_PERMILLE, "model_envelope_permille", "1/1000 of the model's voltage", 20, 500, 150) \
    X(CFG_TRACK_LOW_PERMILLE, "track_low_permille", "1/1000 of the set point (0 stop)", 0, 900, 0)           \
    X(CFG_HOPPER_ON_MS, "hopper_on_ms", "ms", 10, 60000, 2000)                                               \
    X(CFG_HOPPER_OFF_MS, "hopper_off_ms", "ms", 10, 60000, 1000)                                             \
    X(CFG_TRACK_STUCK_MS, "track_stuck_ms", "ms (0 off)", 0, 3600000, 60000)                                 \
    X(CFG_GATE_DIST_DMM, "gate_dist_dmm", "0.1 mm (0 none)", 0, 20000, 0)                                    \
    X(CFG_GATE_TAU_S, "gate_tau_s", "s", 1, 3600, 10)                                                        \
    X(CFG_GATE_BOUND_PERMILLE, "gate_bound_permille", "1/1000", 1000, 3000, 1500)                            \
    X(CFG_GATE_CORR_E4, "gate_corr_e4", "1/10000", 3333, 30000, 10000)                                       \
    X(CFG_RATE_PITCH_DMM, "rate_pitch_dmm", "0.1 mm (0 measured)", 0, 10000, 0)

/* sweep_vmax_dV (row 20): the identification sweep's highest voltage
 * (sweep.h). The sweep may cross the resonance guard and f_max, so it is
 * held to a voltage where the beam's motion at its resonance stays far
 * inside the motion limit: 40 V gives 16 um on the nominal beam and
 * 18 um on a feeder 30 % heavier, a fifth of amp_max_cum's 100 um; 100 V
 * (the most it takes) about half.
 * io_debounce_ms (row 21): how long a digital input must hold a new level
 * before it counts (firmware/app/io.h; 0: every burst of raw edges that
 * leaves a new level at a 1 ms poll counts).
 * track_mode, track_on_ms, track_off_ms (rows 22-24): the track control's
 * mode and timers (a part-presence sensor blocked for track_on_ms: the
 * track is full; free for track_off_ms: it feeds again); a recipe holds
 * them with its set point (store/recipe.h). Gaps shorter than the timer
 * restart it, so 10 ms is the least that still filters a passing part.
 * model_envelope_permille (row 25): the closed loop's envelope around the
 * model's voltage for the set point (firmware/app/regulator.h).
 * track_low_permille, hopper_on_ms, hopper_off_ms, track_stuck_ms (rows
 * 26-29, firmware/app/track_control.h): the drive held at this fraction of its set
 * point's voltage while the track is full (0: ramped to zero; at most 0.9,
 * a hold is a hold); the hopper's start and stop delays on its sensor; how
 * long a track sensor may stay blocked with the drive on before it is
 * judged stuck (0: never judged). They belong to the machine (its hopper,
 * its sensors' places, its longest pause), not to a part type: a recipe
 * does not hold them.
 *
 * gate_dist_dmm .. rate_pitch_dmm (rows 30-34): the gates' speed and the
 * estimator's correction (firmware/app/gate.h), the feed rate's pitch
 * (firmware/app/feed_rate.h). gate_corr_e4 is written by the firmware as
 * the correction moves (so `save` stores it) and reset to 10000 by a new
 * coefficient set. */

#endif
