/* coeffs.h - the numbers the firmware takes from the model: the observer's
 * exact (zero-order-hold) modal discretization, its output and correction
 * gains, the sine table and the part-transport table.
 *
 * Never written by hand: `feeder-model codegen` computes them from the
 * parameter file at build time into build/<target>/gen/feeder_coeffs.h,
 * whose FEEDER_COEFFS_INIT initialises a fw_coeffs (coeffs.c). host-sim
 * builds the same struct at run time from the same code (for other
 * parameter files and tick rates); a test checks the two agree.
 *
 * Fixed-point units, chosen here:
 *   LSB_Y = 2^-38 m (3.64 pm): platform displacement along the beam normal.
 *           Range +-7.8 mm; the largest amplitude in the operating range is
 *           ~0.1 mm, so int32 states keep 16 bits of headroom and 1e-7 of
 *           the amplitude in resolution.
 *   LSB_A = 2^-12 m/s^2 (0.24 mm/s^2): acceleration. Range +-524288 m/s^2;
 *           the sensor resolves ~0.25 m/s^2, so nothing is lost.
 *   voltages in mV (int32), the drive amplitude in 2^-10 mV.
 *   Qm.n: a signed fixed-point number with n fraction bits.
 *
 * Observer states, per mode r (normalised so the update matrix is a
 * contraction with entries of magnitude < 1, which suits Q1.31):
 *   p_r = c_r eta_r          the mode's share of the tip displacement (LSB_Y)
 *   q_r = c_r eta_r' / w_r   the same, from its velocity (LSB_Y)
 * with c_r the mode's tip participation. */
#ifndef FW_COEFFS_H
#define FW_COEFFS_H

#include <stdint.h>

enum {
    FW_MAX_MODES = 4,
    FW_SINE_BITS = 8, /* 256-entry sine table (drive.c: its error) */
    FW_SINE_SIZE = 1 << FW_SINE_BITS,
    FW_PHI_SIZE = 1024, /* entries of the speed table */
    FW_RESP_SIZE = 512, /* entries of the response table */
    FW_BAND_STEPS = 4,  /* frequency steps of the multi-motion bands */
    FW_BAND_SLOTS = 4,  /* bands per step */
    FW_LOCKIN_AVG = 4,  /* ticks the lock-in's input averages (observer.h) */
    /* Fixed shifts of the scaled coefficients below: constants, so the
     * tick's 64-bit shifts compile to a few instructions (the generator
     * refuses a parameter set whose coefficients do not fit them). */
    FW_W_SHIFT = 15,  /* w_r: omega below 65536 rad/s (10.4 kHz) */
    FW_K_SHIFT = 22,  /* kp, kq: up to ~500 LSB_A per LSB_Y (stiff modes) */
    FW_U_SHIFT = 2,   /* the observer's input u in 2^-2 mV (so B fits at 20 kHz) */
    FW_KD_SHIFT = 33, /* kd: the high word, halved */
    FW_L_SHIFT = 32,  /* lp, lq: the high word of lp * (e << 4) */
};

/* One mode's numbers, together so the tick walks one pointer. */
typedef struct {
    /* [p q]+ = A [p q] + B u: A in Q1.31 (a contraction: |a| < 1), B in
     * LSB_Y * 2^-31 per input unit (u in 2^-FW_U_SHIFT mV: at 20 kHz the
     * stiffest mode's B is 1.4 LSB_Y per mV, over Q1.31 per mV). The tick sums the products' high words
     * (SMMLA) and doubles: 3 truncations of 1 LSB per state and tick,
     * about -3 LSB_Y of bias (a constant offset of a few nm through the
     * slowest mode) and noise far below the amplitude's resolution. */
    int32_t a11, a12, a21, a22;
    int32_t b1, b2;
    /* tip velocity: ydot (m/s * 2^21) = sum (w q) >> 32, w = omega in
     * rad/s * 2^FW_W_SHIFT (so omega below 65536 rad/s) */
    int32_t w;
    /* tip acceleration (an accelerometer along the beam normal), LSB_A:
     * a = sum (kp p + kq q) >> FW_K_SHIFT + (kd u) >> FW_KD_SHIFT, u as for B */
    int32_t kp, kq;
    /* sensor correction (steady-state Kalman gains of the model), with
     * e = measured - predicted acceleration (LSB_A), taken as e << 4
     * (2^-16 m/s^2) for resolution: p += (lp (e << 4)) >> FW_L_SHIFT */
    int32_t lp, lq;
} fw_mode_coeffs;

/* One band of drive points where a part can keep more than one motion:
 * lo_g2_q16 <= Gamma^2 (Q16.16) < hi_g2_q16, of kind FW_BAND_* (0: the
 * slot is unused, all three 0). */
enum { FW_BAND_NONE = 0, FW_BAND_BOUNCE = 1, FW_BAND_LONG = 2 };
typedef struct {
    int32_t kind;
    int32_t lo_g2_q16, hi_g2_q16;
} fw_band;

/* Per frequency step k < n_steps (f_first_cHz + k f_step_cHz; a drive
 * frequency uses the nearest step) up to FW_BAND_SLOTS bands, sorted by
 * lo, the used ones first: FW_BAND_BOUNCE where a bounce that never rests
 * coexists with the table's motion (the motion from rest), FW_BAND_LONG
 * where the table's own motion rests only every many cycles (from its
 * first period doubling); computed for restitution_q15 (Q15). */
typedef struct {
    uint32_t n_steps; /* 0..FW_BAND_STEPS */
    int32_t f_first_cHz, f_step_cHz;
    int32_t restitution_q15;
    fw_band band[FW_BAND_STEPS][FW_BAND_SLOTS];
} fw_bands;

typedef struct fw_coeffs {
    uint32_t tick_hz;
    uint32_t n_modes; /* 1..FW_MAX_MODES */
    fw_mode_coeffs mode[FW_MAX_MODES];
    int32_t kd; /* the acceleration's feedthrough, >> FW_KD_SHIFT */

    /* C L: what a correction by e moves the predicted acceleration, Q2.30 */
    int32_t cl_q30;

    /* The observer's own steady response at f = i * resp_step_cHz (i <
     * FW_RESP_SIZE): the mean of the accelerations it predicts at the last
     * FW_LOCKIN_AVG ticks per volt commanded, as a phasor against the
     * drive phase, LSB_A per mV in Q16.16 (real, imaginary). For the
     * lock-in correction (observer.h), which demodulates that mean. */
    int32_t resp[FW_RESP_SIZE][2];
    int32_t resp_step_cHz;

    /* geometry and the part */
    int32_t sin_alpha_q30; /* vertical = sin(alpha) x normal */
    int32_t g_lsb_a;       /* g in LSB_A */
    int32_t restitution_q15;
    int32_t resonance_cHz; /* first resonance (FRF peak) */

    /* Throw number from the amplitude, without a square root:
     * Gamma^2 (Q16.16) = (A2 * kw) >> 24, A2 = (y^2 + z^2) in 2^-48 m^2,
     * kw (Q8.24) = kw_ref * (f / f_ref)^4, f_ref = phi_f_ref_cHz. */
    int32_t kw_ref_q24;
    int32_t f_ref_cHz;

    /* Speed table: phi[i] = Phi(Gamma) (Q8.24) at Gamma^2 = 1 + i * step,
     * step = (gamma2_max - 1) / (FW_PHI_SIZE - 1); speed = (g cot(alpha) / w) Phi.
     * v_ref_um_s = g cot(alpha) / w_ref in um/s (Q16.16), so
     * speed = v_ref * Phi * (f_ref / f). */
    int32_t gamma2_max_q16;
    int32_t phi_index_scale; /* index = ((G2 - 1.0) * scale) >> 32, Q16 G2 */
    int32_t v_ref_um_s_q16;
    uint32_t phi[FW_PHI_SIZE];

    int16_t sine[FW_SINE_SIZE + 1]; /* Q1.15, one extra entry for interpolation */

    /* The multi-motion bands commissioning found (read by the background
     * only, through coeff_set_bands: firmware/app/approach.c; never by the
     * tick). Last, so that a set stored as version 1 (without them, by an
     * older firmware) keeps its image's layout: its record ends where they
     * begin (coeff_store.h), and it has none. n_steps 0: none (the
     * built-in set): the firmware does what it did without them. */
    fw_bands bands;
} fw_coeffs;

/* The build's coefficients (from the generated header). */
extern const fw_coeffs fw_coeffs_default;

#endif
