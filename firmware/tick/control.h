/* control.h - the tick's state: tick/ only (tick.c, and the tick's
 * modules through the pointers it passes). Everything outside tick/ reads
 * and changes it through tick.h; the tests and host-sim's plant look in
 * through control() as a white box (a test may read anything, the
 * firmware may not).
 *
 * Writers (firmware/tick/shared.h for the rules): each field below names the
 * context that writes it. BACKGROUND writes only inside tick.c's masked
 * sections (tick.h's commands); TICK reads BACKGROUND's words as they are,
 * since it preempts BACKGROUND and BACKGROUND writes its multi-word groups
 * under the mask. */
#ifndef FW_CONTROL_H
#define FW_CONTROL_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/tick/coeffs.h"
#include "firmware/tick/drive.h"
#include "firmware/tick/guard.h"
#include "firmware/tick/observer.h"
#include "firmware/tick/sensor_fe.h"
#include "firmware/tick/transport.h"

typedef struct {
    const fw_coeffs *c;  /* INIT; BACKGROUND (tick_install, under the mask) */
    drive_state drive;   /* TICK (phase, ramp); BACKGROUND sets targets under the mask */
    observer_state obs;  /* TICK; BACKGROUND: kappa, demod_shift, e_mask (under the mask) */
    transport_state est; /* TICK; BACKGROUND: frequency factors (under the mask) */
    guard_state guard;   /* guard.h */
    sensor_fe_state fe;  /* sensor_fe.h */
    uint32_t ticks;      /* TICK: ticks whose guard checks ran (tick_count) */
    bool outputs_on;     /* TICK (off), BACKGROUND (on, under the mask): the bridge is driven */
    bool started;        /* INIT: hal_tick_start succeeded (tick_start) */
    uint32_t idle_us;    /* BACKGROUND, no tick: hal_time_us() up to which the count has moved */
    /* the main loop's liveness, as the tick sees it */
    uint32_t main_beat;     /* BACKGROUND: +1 per main-loop pass (tick_main_beat) */
    uint32_t beat_seen;     /* TICK: main_beat when it last moved */
    uint32_t beat_deadline; /* TICK: the tick count by which it must move again */
    uint32_t beat_limit;    /* INIT: the bound, in ticks */
    bool main_stalled;      /* TICK: the bound was missed; outputs off for good */
} control_ctx;

/* The one instance (tick/ and white-box tests only). */
control_ctx *control(void);

#endif
