/* coeff_bounds.h - the ranges of every coefficient-set field the tick
 * reads: the one place that the check (coeff_blob.c, coeff_loop.c), the
 * generator (model/codegen.c: it refuses to write a set outside them) and
 * the analysis (tests/analysis/eva/harness.c: EVA runs the tick with each
 * field any value in its range; tests/firmware/test_bounds_sets.c: random
 * accepted sets at these edges) read. Plain integer macros, no types: a
 * host tool needs nothing else of the firmware.
 *
 * Each range is what the generator produces over its domain (ticks of
 * 20..50 kHz, first resonances 10 Hz..f_ref, first-mode damping up to 0.5,
 * moment factors 0.1..10, sensor and process noise options) with margin,
 * or what the tick's arithmetic needs, whichever is narrower. Units and
 * formats are coeffs.h's. Who reads: any context (constants). */
#ifndef FW_COEFF_BOUNDS_H
#define FW_COEFF_BOUNDS_H

/* ---- per mode (modes 0 .. n_modes - 1) ---- */

/* a11..a22, Q1.31: any but -2^31 (the stability tests negate) */
#define COEFF_A_MIN (-2147483647)
#define COEFF_A_MAX 2147483647

/* b1, b2: |b| <= 2^30, so one tick's input moves a state by at most
 * b u 2^-31 <= 2^21 LSB_Y at |u| < 2^22 (300 V, kappa 2) */
#define COEFF_B_ABS_MAX        (1 << 30)
/* the first mode must be driven: b = 0 would blind the model-only
 * motion limit (the first mode's tip motion per volt is what it bounds).
 * The generator's least at 50 kHz and a moment factor 0.1: b1 3.2e5,
 * b2 1.9e7 */
#define COEFF_B1_MODE0_ABS_MIN (1 << 16)
#define COEFF_B2_MODE0_ABS_MIN (1 << 22)

/* w = omega 2^15: 10 Hz .. (2^31 - 1) / 2^15 rad/s (10.4 kHz), increasing */
#define COEFF_W_MIN 2058874 /* 2 pi 10 2^15 */
#define COEFF_W_MAX 2147483647

/* kp = -omega^2 LSB_Y / LSB_A 2^22 = -w^2 / 2^34 (coeffs.h): the check
 * requires it within COEFF_KP_TOL of that, so the stiffness the tick
 * uses is the mode's own; the magnitude follows from w's range (< 2^28) */
#define COEFF_KP_TOL   2
/* kq = -2 zeta omega^2 (same scale): -2^31 < kq <= 0, and zeta at most
 * COEFF_ZETA_MAX (kq >= -2 ZETA_MAX |kp|): an over-damped higher mode may
 * reach zeta ~ 20 when the first has 0.5 */
#define COEFF_ZETA_MAX 32
#define COEFF_KQ_MIN   (-2147483647)

/* lp, lq: LSB_Y per 2^-16 m/s^2, high word: |l| <= 2^29, so a correction
 * by the largest innovation (2^27 LSB_A, e 16 < 2^31) moves a state by
 * at most 2^28 per tick (a lying sensor's worst); the generator's largest
 * 1.5e8 */
#define COEFF_L_ABS_MAX (1 << 29)

/* the corrected observer loop A (I - L C), which the observer iterates
 * with the sensor on: ||(A (I - L C))^N||_inf < 1/2 for N = 2^LOOP_LOG2_N
 * (coeff_loop.c), i.e. a spectral radius below 2^(-1/N) = 1 - 1.06e-5;
 * the generator's sets are far inside (its gains damp the sensed modes
 * by a factor 10 and more; the least damped open-loop mode it writes,
 * zeta 0.02 at 100 Hz at 50 kHz, decays at 2.5e-4 a tick) */
#define COEFF_LOOP_LOG2_N 16

/* the open loop (the sensor off): a mode's input can not take its states
 * past 2^28 (coeff_loop.h coeff_mode_gain_ok): sum_j ||A^j|| |b| U 2^-32
 * <= 2^28 with U the largest input's amplitude, |u| = |kappa| |v| 2^FW_U_SHIFT <= 2 x
 * 300 V x 4 (kappa within the disk |kappa|^2 <= 2 and [0.5, 2] on the real
 * axis, observer.c; vmax_dV <= 3000). The generator's nominal set uses
 * a third of it, the lightly damped test plant (300 Hz) 86 %. The sum is taken over at most
 * COEFF_GAIN_STEPS_MAX ticks, by which ||A^j|| must be below 2^-20:
 * zeta omega / tick_hz >= 1e-4 (zeta 0.02 at 40 Hz at 50 kHz) */
#define COEFF_U_ABS_MAX      2400000u
#define COEFF_GAIN_STEPS_MAX (1u << 17)
/* and the predicted acceleration C x from those states within the
 * observer's bound on cx: sum_r (|kp| + |kq|) |x_r|max 2^-22 <= 2^26 LSB_A
 * (the generator's nominal set: 1/8 of it) */
#define COEFF_CX_ABS_MAX     (1u << 26)
/* and the tip velocity ydot = sum_r w_r q_r 2^-32 (m/s 2^21) within 2^23
 * (8 m/s; transport.h's bound): sum_r w_r |x_r|max 2^-32 <= 2^23 (the
 * lightly damped test plant at 300 V: 40 % of it) */
#define COEFF_YDOT_ABS_MAX   (1u << 23)

/* ---- the whole set ---- */

/* kd, >> 33: any but -2^31 (|kd u| >> 33 < 2^21 LSB_A for |u| < 2^23) */
#define COEFF_KD_ABS_MAX     2147483647
/* cl_q30: C L in [0, 1) */
#define COEFF_CL_MIN         0
#define COEFF_CL_MAX         ((1 << 30) - 1)
/* resp parts, Q16.16 LSB_A per mV: |v| < 2^30 */
#define COEFF_RESP_ABS_MAX   ((1 << 30) - 1)
/* |511 resp_step - f_ref| <= this, cHz (the generator's rounding) */
#define COEFF_RESP_REACH_CHZ 256
/* sin(alpha) Q30: alpha 1..90 deg */
#define COEFF_SIN_MIN        18740330 /* sin(1 deg) 2^30 */
#define COEFF_SIN_MAX        (1 << 30)
/* g in LSB_A: 1..20 m/s^2 */
#define COEFF_G_MIN          4096
#define COEFF_G_MAX          81920
/* restitution Q15: [0, 1) */
#define COEFF_E_MIN          0
#define COEFF_E_MAX          32767
/* first resonance, cHz: 10 Hz..f_ref, and 0.5..2 x the first mode's */
#define COEFF_RES_MIN        1000
/* kw_ref Q8.24: positive */
#define COEFF_KW_MIN         1
#define COEFF_KW_MAX         2147483647
/* f_ref, cHz: 10 Hz .. 50 tick_hz (Nyquist, checked apart) */
#define COEFF_FREF_MIN       1000
#define COEFF_FREF_MAX       2147483647
/* gamma2_max Q16.16: Gamma_max 1.5 .. 16 (the generator's option) */
#define COEFF_G2MAX_MIN      147456
#define COEFF_G2MAX_MAX      16777216
/* phi_index_scale: the check requires the largest index the tick forms
 * ((gamma2_max - 1 - 1.0) scale >> 32) to be at most FW_PHI_SIZE - 2 and
 * within COEFF_SCALE_TOL_LOG2 (1/1024) of exact: the generator rounds it
 * down. Its range follows from gamma2_max's: */
#define COEFF_SCALE_MIN      1
#define COEFF_SCALE_MAX      2147483647
#define COEFF_SCALE_TOL_LOG2 10
/* v_ref, Q16.16 um/s: positive */
#define COEFF_VREF_MIN       1
#define COEFF_VREF_MAX       2147483647
/* phi, Q8.24: [0, 128), phi[0] = 0 */
#define COEFF_PHI_MAX        2147483647u

/* ---- the multi-motion bands (coeffs.h fw_bands; the background reads
 * them, approach.c) ---- */
/* n_steps 0..FW_BAND_STEPS (4); with steps: f_first within
 * COEFF_FREF_MIN..f_ref, f_step >= 0 (0 only with one step), the last
 * step at most f_ref; the restitution as COEFF_E_*; each used band's
 * kind 1..COEFF_BAND_KIND_MAX, COEFF_BAND_G2_MIN <= lo < hi <=
 * gamma2_max; sorted by lo, unused slots (and steps) all 0. The least lo:
 * a period-1 bounce exists from Gamma = pi (1 - e) / (1 + e), 0.1 at
 * e = 0.94 (Gamma^2 0.01) */
#define COEFF_BAND_STEPS_MAX 4
#define COEFF_BAND_KIND_MAX  2
#define COEFF_BAND_G2_MIN    655 /* Gamma^2 0.01, Q16 */

#endif
