/* feed_rate.h - a parts-per-minute set point (SetFeedRate): the speed
 * loop (regulator.h, SetSpeed's, itself on the model estimate corrected by
 * the gates) is the fast inner loop; the count of parts at the track-end
 * gate (GATE1) is the slow, drift-free outer loop.
 *
 * The speed asked of the inner loop, every FEED_RATE_EVERY_MS:
 *   v = pitch (R / 60 + n_err / T_i),  n_err = R (t - t0) / 60 - (N - N0)
 * n_err the parts owed since the count began (the first GATE1 passage with
 * the drive RUNNING: t0, N0), T_i = FEED_RATE_TI_S; an integral on the
 * count, so the mean rate is R whatever the pitch's or the model's error
 * (they only change the loop's gain). pitch: rate_pitch_dmm, else the
 * gates' measured pitch (gate.h), else refused (wrong-state). n_err is
 * held within +-R T_i / 120 (the outer loop moves the speed by at most
 * half of R pitch / 60) and does not grow while the inner loop is
 * saturated (anti-windup). `saturated` (FEED_RATE_SATURATED): the inner
 * loop saturated, the speed asked beyond what the table and the limits
 * give at that frequency, or n_err held at its limit, for FEED_RATE_SAT_MS.
 *
 * SetDrive, SetSpeed and SetAmplitude end it (the regulator's set point is
 * no longer the rate's), as do a stop and a fault.
 *
 * Contexts: BACKGROUND (protocol.c; app.c every ms). */
#ifndef FW_FEED_RATE_H
#define FW_FEED_RATE_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/base/status.h"

#define FEED_RATE_EVERY_MS 100u
#define FEED_RATE_TI_S     8u
#define FEED_RATE_SAT_MS   2000u
#define FEED_RATE_MAX_CPM  60000u /* 600 parts/min */

#define FEED_RATE_ACTIVE    0x01u
#define FEED_RATE_SATURATED 0x02u
#define FEED_RATE_COUNTING  0x04u /* the count has begun */
#define FEED_RATE_BRANCH    0x08u /* the gates' branch (gate.h) */
#define FEED_RATE_MEASURING 0x10u /* the gates measure the speed (a pair within the stale time) */

typedef struct {
    uint8_t flags;       /* FEED_RATE_* */
    uint32_t set_cpm;    /* the set point, 0.01 parts/min */
    uint32_t speed_cmm;  /* the speed asked of the inner loop, 0.01 mm/s */
    int32_t n_err_milli; /* parts owed, 1/1000 */
} feed_rate_status;

/* INIT. */
void feed_rate_init(void);

/* BACKGROUND. rate 0.01 parts/min (1..FEED_RATE_MAX_CPM), f_cHz and
 * ramp_ms as SetSpeed. Refused (nothing changes): out-of-range, no
 * track-end gate on the board or no pitch (wrong-state), whatever SetSpeed
 * refuses. The same set point again is a keep-alive. */
fw_status feed_rate_set(uint32_t rate_cpm, uint32_t f_cHz, uint32_t ramp_ms);

/* BACKGROUND, every ms, before regulator_poll. */
void feed_rate_poll(void);

void feed_rate_get(feed_rate_status *s);

#endif
