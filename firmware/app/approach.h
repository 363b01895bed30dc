/* approach.h - the way SetSpeed reaches its set point, so that the part
 * lands on the table's motion, and the multi-motion flag.
 *
 * Why. A bouncy part has more than one periodic motion at some drive
 * points: the motion from rest (the speed table's, feeder-model speed's)
 * and bounces that never rest; which one it keeps depends on the way
 * there (docs/control.md, "the part estimator"). A part that rests
 * forgets its past, so the path that lands on the table's motion is one
 * on which the part rests and then climbs: from rest (or below) up to the
 * set point the part follows the motion from rest (the up branch of
 * feeder-model hysteresis is the table's).
 *
 * The path (approach_begin decides, approach_target_cum applies it):
 * while the drive runs, when the estimated part has bounced
 * (transport_bouncing) in the last APPROACH_MEMORY_MS, or the
 * multi-motion flag's undetermined latch is up, or the set point's
 * amplitude is below the platform's measured one (the way comes from
 * above: without the commissioning's bands the firmware can not tell
 * whether it crosses one), the loop first takes the amplitude down at the
 * slew limit to Gamma_low = 0.5 (the estimator's throw number,
 * APPROACH_G2_REST; the amplitude the observer has there, which does not
 * lag as the lock-in's does) and holds it there for at least APPROACH_HOLD_MS of
 * feeder time (the 1 ms background's calls) and until the estimated part
 * has rested for APPROACH_REST_MS, at most APPROACH_MAX_MS in all; then
 * it climbs to the set point's amplitude (at the slew limit, the loop as
 * ever) and the loop holds it. Why 0.5: below lift-off (Gamma 1) a part
 * that rests stays at rest, and no bounce once a cycle (nor any slower
 * one) exists below Gamma_b = pi (1 - e) / (1 + e): 0.5 is below it for
 * a restitution up to 0.72. Not the set's e: commissioning does not
 * measure it (calibrate-speed fits the tilt), and the bouncy test plant
 * (0.6) runs on sets of 0.3. From IDLE, or from below with the part
 * resting once a cycle, the loop goes straight there (from a once-a-cycle
 * motion no path down was found that catches a bounce). Cost at the
 * default slew (1000 V/s), from 200 V / 260 Hz to 10 mm/s at 250 Hz: down
 * to 68 V (Gamma 0.5), 0.1 s held, up to 151 V: the part at 10 mm/s 0.35 s after
 * the command, against 0.15 s straight there.
 *
 * The multi-motion flag (SUP_FLAG_MULTI_MOTION, live, approach_poll every
 * ms): up while
 *   - the estimated part bounces carrying a speed that differs from the
 *     table's by more than 1/16 of it (APPROACH_TOL_SHIFT) plus 0.5 mm/s, held
 *     APPROACH_FLAG_HOLD_MS after the last such reading (a bounce rests now
 *     and then); or
 *   - undetermined: the part bounced at a higher throw number (Gamma^2 more
 *     than 1/8 above the present one), the drive came down without passing
 *     below Gamma 0.5, and the estimate follows the table: the true part
 *     may have kept the bounce (the estimator can not know which motion a
 *     part caught in a long bounce lands on). The latch drops below
 *     Gamma 0.5 (APPROACH_G2_REST, the part rests), after the way's hold
 *     and when the drive stops.
 * After a change out of a bounce higher up (the latch's condition, the
 * estimated part bouncing or not), until the gates time a pair after it
 * (a pair from before timed the motion it left), Status reports the
 * table's speed, the likelier motion (sup_report_table).
 * With the commissioning's bands (coeffs.h fw_bands; docs/control.md, "The
 * multi-motion bands"): the way goes down only when the path from the
 * present point meets a band (from above, or after a bounce), and only to
 * 1/8 below the lowest band at the frequency (held until the estimated
 * part rested: above lift-off, one rest); a set point inside a band raises
 * the flag at once when the part may carry another motion there (reached
 * from above or after a bounce; approach_begin, approach_set_drive), until
 * the part is below the lowest band, the way has rested it, or the drive
 * stops; the undetermined latch holds only inside a band. A set without
 * bands (n_steps 0): as above.
 *
 * Calling contexts: all BACKGROUND (regulator.c; app.c every ms). */
#ifndef FW_APPROACH_H
#define FW_APPROACH_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/tick/tick.h"

#define APPROACH_MEMORY_MS    1000u /* a bounce this recent: the part may still carry it */
#define APPROACH_HOLD_MS      100u  /* the least time at Gamma_low */
#define APPROACH_REST_MS      50u   /* the estimated part at rest this long */
#define APPROACH_MAX_MS       1000u /* the way down and the hold, at most */
#define APPROACH_TOL_SHIFT    4     /* a carried speed 1/16 (6.25 %) of the table's */
#define APPROACH_TOL_CMM_S    50    /* plus 0.5 mm/s from it: another motion */
#define APPROACH_G2_REST      16384 /* Gamma^2 Q16 (Gamma 0.5, Gamma_low's ceiling): below it the part rests */
#define APPROACH_FLAG_HOLD_MS 250u

/* INIT. */
void approach_init(void);

/* INIT/BACKGROUND (coeff_set.c, whenever a set is installed): the running
 * set's bands (coeff_set_bands), NULL or none: without. */
void approach_use_bands(const fw_bands *bands);

/* BACKGROUND: SetSpeed or SetAmplitude accepted, set_cum its amplitude
 * (0.01 um), meas_cum the platform amplitude measured now; way: a speed
 * while the drive runs (else straight there). */
void approach_begin(uint32_t set_cum, uint32_t meas_cum, uint32_t f_cHz, bool way);

/* BACKGROUND: SetDrive accepted (v_dV, f_cHz): the flag up at once if the
 * set point lies in a band and the part may carry another motion there
 * (nothing without bands). */
void approach_set_drive(uint32_t v_dV, uint32_t f_cHz);

/* BACKGROUND: the loop lets go (SetDrive, a stop, a fault). */
void approach_cancel(void);

/* BACKGROUND, every ms while the loop regulates on speed: the amplitude
 * to hold now (0.01 um), set_cum's or the way's. */
uint32_t approach_target_cum(uint32_t set_cum);

/* BACKGROUND, every ms (app.c): the part's history and the flag. */
void approach_poll(void);

#endif
