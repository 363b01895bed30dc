/* coeff_loop.h - the stability of the observer's corrected loop: with the
 * sensor on, the observer's error iterates x+ = A (I - L C) x (A the
 * modes' update matrices, L their Kalman gains lp lq, C the output row kp
 * kq; coeffs.h), which must be stable for the states to stay bounded.
 * A alone being stable (coeff_blob.c) says nothing of it: a set with lp
 * doubled and lq = 0 has every A stable and a corrected loop that
 * diverges within 100 ticks.
 *
 * Who calls: coeff_blob_check, BACKGROUND (about 16 x 8^3 64-bit
 * multiply-adds). */
#ifndef FW_COEFF_LOOP_H
#define FW_COEFF_LOOP_H

#include <stdbool.h>
#include <stdint.h>

/* A mode's blob words: a11 a12 a21 a22 b1 b2 w kp kq lp lq. */
enum { COEFF_LOOP_MODES = 4, COEFF_LOOP_WORDS = 11 };

/* true if ||(A (I - L C))^N||_inf < 1/2, N = 2^COEFF_LOOP_LOG2_N
 * (coeff_bounds.h), for the first n (1..COEFF_LOOP_MODES) modes of m;
 * their lp, lq within COEFF_L_ABS_MAX and no word -2^31 (checked
 * before). In block floating point: mantissas below 2^29 with a common
 * exponent, renormalised after each squaring (a relative error near
 * 2^-26 per squaring, far below the margin the test decides by). */
bool coeff_loop_stable(const int32_t m[][COEFF_LOOP_WORDS], uint32_t n);

/* A bound on a mode's states (LSB_Y; its COEFF_LOOP_WORDS blob words at
 * m) with the sensor off, if it is within the observer's bound 2^28
 * (observer.h), else 0:
 * sum_j ||A^j||_inf max(|b1|, |b2|) COEFF_U_ABS_MAX 2^-32 <= 2^28 (the
 * peak of its response to a sine of amplitude U, coeff_loop.c), the
 * sum taken term by term until ||A^j|| < 2^-20; false if that takes more
 * than COEFF_GAIN_STEPS_MAX terms (about 25 ms each on the Cortex-M4 at
 * most: BACKGROUND, at boot and activation). */
uint32_t coeff_mode_state_bound(const int32_t *m);

#endif
