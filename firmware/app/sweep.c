/* sweep.c - see sweep.h. BACKGROUND only. */
#include "firmware/app/sweep.h"

#include "firmware/base/assert.h"
#include "firmware/app/supervisor.h"
#include "firmware/base/deadline.h"
#include "firmware/base/fixed.h"
#include "firmware/proto/link.h"
#include "firmware/store/config.h"
#include "firmware/tick/tick.h"

typedef enum { SW_IDLE = 0, SW_SETTLE, SW_ENDING } sweep_phase;

typedef struct {
    sweep_phase phase;
    uint32_t f0, step, n; /* cHz, cHz, points */
    uint32_t v_dV;
    uint32_t dwell_ticks, ramp_ticks;
    uint32_t next;               /* point being measured */
    uint32_t due;                /* tick_count() at which it is measured */
    uint32_t avg_ticks;          /* the window before due over which the lock-in is averaged */
    int64_t sum_s, sum_c, sum_u; /* the lock-in's phasors summed over the window, once per poll */
    uint32_t n_sum;
    uint32_t end_deadline; /* ENDING: the result goes out by then whatever the drive does */
    uint32_t quiet_until;  /* ENDING, drive off: the lock-in's decay (0: not off yet) */
    uint32_t timeouts0;    /* sup_timeouts() at the start */
    sweep_result res;
    sweep_point pt[SWEEP_MAX_POINTS];
} sweep_state;

static sweep_state S;

void sweep_init(void)
{
    S = (sweep_state){0};
    S.res.status = SWEEP_ABORTED;
    S.res.cross_offset_dHz = -128;
}

bool sweep_active(void)
{
    return S.phase != SW_IDLE;
}

void sweep_last_result(sweep_result *r)
{
    *r = S.res;
}

unsigned sweep_points(const sweep_point **p)
{
    *p = S.pt;
    return S.res.points;
}

/* ---- arithmetic (pure) ---- */

/* atan(2^-i) in 1e-4 deg */
static const int32_t ATAN_TAB[20] = {450000, 265651, 140362, 71250, 35763, 17899, 8952, 4476, 2238, 1119,
                                     560,    280,    140,    70,    35,    17,    9,    4,    2,    1};

int32_t sweep_atan2_cdeg(int64_t y, int64_t x)
{
    if (x == 0 && y == 0) {
        return 0;
    }
    /* into the right half plane: the angle from there plus 180 deg */
    int32_t base = 0;
    if (x < 0) {
        x = -x;
        y = -y;
        base = 1800000;
    }
    /* between 2^27 and 2^29: enough bits for 20 iterations, and the
     * rotations (growth 1.65) stay inside int32 (at most 36 halvings or
     * doublings of a 64-bit value) */
    while (x >= ((int64_t)1 << 29) || y >= ((int64_t)1 << 29) || y <= -((int64_t)1 << 29)) {
        x /= 2;
        y /= 2;
    }
    while (x < ((int64_t)1 << 27) && y < ((int64_t)1 << 27) && y > -((int64_t)1 << 27)) {
        x *= 2;
        y *= 2;
    }
    int32_t xi = (int32_t)x, yi = (int32_t)y, a = 0;
    for (int i = 0; i < 20; i++) {
        int32_t xs = xi / (1 << i), ys = yi / (1 << i); /* division: yi may be negative (BACKGROUND) */
        if (yi > 0) {
            xi += ys;
            yi -= xs;
            a += ATAN_TAB[i];
        } else {
            xi -= ys;
            yi += xs;
            a -= ATAN_TAB[i];
        }
    }
    int32_t deg = base + a; /* 1e-4 deg, in (-900000, 2700000) */
    if (deg > 1800000) {
        deg -= 3600000;
    }
    int32_t c = deg >= 0 ? (deg + 50) / 100 : -((-deg + 50) / 100);
    return c <= -18000 ? 18000 : c;
}

static int32_t wrap_cdeg(int32_t d)
{
    while (d > 18000) {
        d -= 36000;
    }
    while (d <= -18000) {
        d += 36000;
    }
    return d;
}

/* z = 1 / (displacement gain)^2 up to a constant: (f^2 / g)^2, the
 * ratio scaled by 2^10 (f^2 < 2^32 cHz^2; g >= SWEEP_MIN_PEAK_U keeps
 * the ratio below 2^31 near the peak). Returns false if it does not fit. */
#define SWEEP_MIN_PEAK_U 10000u /* 0.01 m/s^2 per V: below it there is no response to fit */
static bool z_of(const sweep_point *p, int64_t *z)
{
    if (p->gain_u == 0) {
        return false;
    }
    uint64_t q = (((uint64_t)p->f_cHz * p->f_cHz) << 10) / p->gain_u;
    if (q >= ((uint64_t)1 << 31)) {
        return false;
    }
    *z = (int64_t)(q * q);
    return true;
}

static int64_t abs64(int64_t v)
{
    return v < 0 ? -v : v;
}

/* The vertex of the parabola through (u_i, z_i), i = 0, 1, 2 (u in cHz^2),
 * as an offset from u1: (a^2 zb - b^2 za) / (2 (a zb - b za)), a = u0 - u1,
 * b = u2 - u1, za = z0 - z1, zb = z2 - z1; each scaled to 15 and 30 bits
 * so the products fit int64 (3e-5 of the spacing: far below a cHz). */
static bool vertex(int64_t a, int64_t b, int64_t za, int64_t zb, int64_t *off)
{
    int su = 0, sz = 0;
    while ((abs64(a) >> su) >= (1 << 15) || (abs64(b) >> su) >= (1 << 15)) {
        su++;
    }
    while ((abs64(za) >> sz) >= (1 << 30) || (abs64(zb) >> sz) >= (1 << 30)) {
        sz++;
    }
    /* divisions, not shifts: the parts are signed */
    a /= (int64_t)1 << su;
    b /= (int64_t)1 << su;
    za /= (int64_t)1 << sz;
    zb /= (int64_t)1 << sz;
    int64_t den = 2 * (a * zb - b * za);
    if (den >= 0) { /* not a minimum (a < 0 < b, za, zb >= 0: den < 0) */
        return false;
    }
    int64_t num = a * a * zb - b * b * za;
    *off = (num / den) * ((int64_t)1 << su);
    return true;
}

/* The point of the largest displacement response g / f^2 (g_i f_k^2 >
 * g_k f_i^2; g < 2^32 and f^2 < 2^32: the products fit). */
static unsigned largest(const sweep_point *p, unsigned n)
{
    unsigned k = 0;
    for (unsigned i = 1; i < n; i++) {
        uint64_t fi2 = (uint64_t)p[i].f_cHz * p[i].f_cHz, fk2 = (uint64_t)p[k].f_cHz * p[k].f_cHz;
        if ((uint64_t)p[i].gain_u * fk2 > (uint64_t)p[k].gain_u * fi2) {
            k = i;
        }
    }
    return k;
}

/* The peak between points k-1 and k+1 (0 < k < n-1), cHz; 0 if the
 * values do not fit. */
static uint32_t refine_peak(const sweep_point *p, unsigned k)
{
    int64_t z0, z1, z2;
    if (!z_of(&p[k - 1], &z0) || !z_of(&p[k], &z1) || !z_of(&p[k + 1], &z2)) {
        return 0;
    }
    int64_t u0 = (int64_t)p[k - 1].f_cHz * p[k - 1].f_cHz, u1 = (int64_t)p[k].f_cHz * p[k].f_cHz,
            u2 = (int64_t)p[k + 1].f_cHz * p[k + 1].f_cHz;
    int64_t off = 0;
    if (!vertex(u0 - u1, u2 - u1, z0 - z1, z2 - z1, &off)) {
        off = 0;
    }
    int64_t u = u1 + off;
    u = u < u0 ? u0 : u > u2 ? u2 : u;
    return (uint32_t)((fx_isqrt64((uint64_t)u << 2) + 1u) >> 1); /* rounded */
}

/* Where the acceleration's phase crosses target (+-90 deg), interpolated,
 * nearest point k within 3 points; -1 if it does not. */
static int32_t crossing(const sweep_point *p, unsigned n, unsigned k, int32_t target)
{
    unsigned lo = k >= 3 ? k - 3 : 0, hi = k + 3 < n ? k + 3 : n - 1;
    int32_t best = -1, best_f = -1;
    for (unsigned i = lo; i < hi; i++) {
        int32_t d0 = wrap_cdeg(p[i].phase_cdeg - target), d1 = wrap_cdeg(p[i + 1].phase_cdeg - target);
        bool across = (d0 >= 0) != (d1 >= 0) || d0 == 0;
        if (!across || d0 - d1 > 9000 || d1 - d0 > 9000 || d0 == d1) {
            continue; /* no crossing, or the wrap at 180 deg */
        }
        int32_t fc = (int32_t)p[i].f_cHz + (int32_t)(((int64_t)(p[i + 1].f_cHz - p[i].f_cHz) * d0) / (d0 - d1));
        int32_t dist = (int32_t)(i > k ? i - k : k - i);
        if (best < 0 || dist < best) {
            best = dist;
            best_f = fc;
        }
    }
    return best_f;
}

void sweep_analyse(const sweep_point *p, unsigned n, sweep_result *r)
{
    FW_ASSERT(r != 0 && (p != 0 || n == 0) && n <= SWEEP_MAX_POINTS);
    r->points = (uint8_t)n;
    r->reason = SWEEP_REASON_NONE;
    r->resonance_cHz = 0;
    r->peak_gain_mg = 0;
    r->cross_offset_dHz = -128;
    r->status = SWEEP_NO_PEAK;
    if (n < SWEEP_MIN_POINTS) {
        return;
    }
    unsigned k = largest(p, n);
    uint32_t g = p[k].gain_u;
    r->peak_gain_mg = (uint16_t)((g + 500u) / 1000u > 0xFFFFu ? 0xFFFFu : (g + 500u) / 1000u);
    if (k == 0 || k == n - 1 || g < SWEEP_MIN_PEAK_U) {
        return; /* no peak inside the range */
    }
    uint32_t f = refine_peak(p, k);
    if (f == 0) {
        return;
    }
    r->resonance_cHz = (uint16_t)f;
    r->status = SWEEP_DONE;
    /* the sign of the response decides which crossing: the phase at the
     * peak is near it */
    int32_t fc = crossing(p, n, k, p[k].phase_cdeg >= 0 ? 9000 : -9000);
    if (fc >= 0) {
        int32_t o = (fc - (int32_t)f) / 10;
        r->cross_offset_dHz = (int8_t)(o > 127 ? 127 : o < -127 ? -127 : o);
    }
}

/* ---- the sequence (BACKGROUND) ---- */

static uint32_t ticks_per_ms(void)
{
    return tick_coeffs()->tick_hz / 1000u;
}

fw_status sweep_start(const sweep_request *q)
{
    uint32_t res = (uint32_t)tick_coeffs()->resonance_cHz;
    uint32_t f0 = q->f0_cHz ? q->f0_cHz : res * 6u / 10u;
    uint32_t f1 = q->f1_cHz ? q->f1_cHz : res * 14u / 10u;
    uint32_t step = q->step_cHz ? q->step_cHz : (res + 50u) / 100u;
    uint32_t vmax = (uint32_t)cfg_get(CFG_SWEEP_VMAX_DV);
    uint32_t v = q->voltage_500mV ? q->voltage_500mV * 5u : (SWEEP_DEFAULT_V_DV < vmax ? SWEEP_DEFAULT_V_DV : vmax);
    uint32_t dwell = q->dwell_4ms ? q->dwell_4ms * 4u : SWEEP_DEFAULT_DWELL_MS;
    if (f1 > SUP_SWEEP_FMAX_CHZ) {
        f1 = SUP_SWEEP_FMAX_CHZ; /* only a default can be above: the field is 16 bits */
    }
    if (f0 < (uint32_t)cfg_get(CFG_FMIN_CHZ) || f0 >= f1 || step == 0 || v > vmax) {
        return FW_OUT_OF_RANGE;
    }
    uint32_t n = (f1 - f0) / step + 1u;
    if (n < SWEEP_MIN_POINTS || n > SWEEP_MAX_POINTS) {
        return FW_OUT_OF_RANGE;
    }
    if (cfg_get(CFG_SENSOR_MODE) != 1) {
        return FW_NO_SENSOR;
    }
#ifdef SUP_FLAG_SENSOR_FAULT
    sup_status st;
    sup_get_status(&st);
    if (st.faults & SUP_FLAG_SENSOR_FAULT) {
        return FW_FAULT_ACTIVE; /* a sensor found implausible: not until cleared */
    }
#endif
    if (S.phase != SW_IDLE) {
        return FW_WRONG_STATE;
    }
    if (!tick_supervising()) {
        return FW_FAULT_ACTIVE;
    }
    fw_status r = sup_sweep_begin(v, f0);
    if (r != FW_OK) {
        return r;
    }
    uint32_t tpm = ticks_per_ms();
    int32_t slew_v = cfg_get(CFG_SLEW_V_PER_S), slew_hz = cfg_get(CFG_SLEW_HZ_PER_S);
    S.phase = SW_SETTLE;
    S.f0 = f0;
    S.step = step;
    S.n = n;
    S.v_dV = v;
    S.dwell_ticks = dwell * tpm;
    /* the lock-in's output still carries a ripple at twice the drive
     * frequency (up to 0.3 %, observer.h): averaged over the second half of
     * the dwell, at most SWEEP_AVG_MAX_MS, it is gone (> 20 ripple periods
     * at 40 ms and 260 Hz: below 0.01 %), and so is most of the noise */
    S.avg_ticks = (dwell / 2u < SWEEP_AVG_MAX_MS ? dwell / 2u : SWEEP_AVG_MAX_MS) * tpm;
    S.sum_s = S.sum_c = S.sum_u = 0;
    S.n_sum = 0;
    /* a step's frequency ramp: step / slew (cHz over Hz/s: 10 ms per cHz per Hz/s) */
    S.ramp_ticks = (step * 10u + (uint32_t)slew_hz - 1u) / (uint32_t)slew_hz * tpm;
    S.next = 0;
    /* the first point: the voltage's ramp from zero (0.1 V over V/s: 100 ms per dV per V/s) */
    S.due = tick_count() + (v * 100u + (uint32_t)slew_v - 1u) / (uint32_t)slew_v * tpm + S.dwell_ticks;
    S.timeouts0 = sup_timeouts();
    S.res = (sweep_result){.status = SWEEP_ABORTED, .cross_offset_dHz = -128};
    return FW_OK;
}

static void send_point(const sweep_point *p)
{
    proto_msg m = {.cmd = PROTO_SWEEP_POINT};
    m.u.sweep_point.freq_cHz = p->f_cHz;
    uint32_t g = (p->gain_u + 5u) / 10u;
    m.u.sweep_point.gain_10u = g > 0xFFFFFFu ? 0xFFFFFFu : g;
    m.u.sweep_point.phase_cdeg = p->phase_cdeg;
    m.u.sweep_point.voltage_500mV = (uint8_t)(S.v_dV / 5u);
    proto_link_send(&m);
}

static void send_result(void)
{
    proto_msg m = {.cmd = PROTO_SWEEP_RESULT};
    m.u.sweep_result.status = S.res.status;
    m.u.sweep_result.reason = S.res.reason;
    m.u.sweep_result.resonance_cHz = S.res.resonance_cHz;
    m.u.sweep_result.peak_gain_mg = S.res.peak_gain_mg;
    m.u.sweep_result.points = S.res.points;
    m.u.sweep_result.cross_offset_dHz = S.res.cross_offset_dHz;
    proto_link_send(&m);
}

/* The end, completed or not: the drive let go (ramping down), the result
 * out once it is IDLE. */
static void finish(uint8_t reason)
{
    if (reason != SWEEP_REASON_NONE) {
        S.res.status = SWEEP_ABORTED;
        S.res.reason = reason;
        S.res.points = (uint8_t)S.next;
        S.res.resonance_cHz = 0;
        S.res.peak_gain_mg = 0;
        S.res.cross_offset_dHz = -128;
    } else {
        sweep_analyse(S.pt, S.next, &S.res);
    }
    sup_sweep_end();
    S.phase = SW_ENDING;
    S.quiet_until = 0;
    /* 0.1 V over V/s from the sweep's voltage, plus margin: 2 s at least */
    S.end_deadline = tick_count() + 2000u * ticks_per_ms();
}

/* Why the sweep can not go on, or SWEEP_REASON_NONE. */
static uint8_t abort_reason(void)
{
    sup_status s;
    sup_get_status(&s);
    if (s.state == SUP_FAULT) {
        return (s.faults & SUP_FAULT_OVERTRAVEL) ? SWEEP_REASON_ACCEL_LIMIT : SWEEP_REASON_FAULT;
    }
    if (sup_timeouts() != S.timeouts0) {
        return SWEEP_REASON_TIMEOUT;
    }
    if (s.state != SUP_RAMPING && s.state != SUP_RUNNING) {
        return SWEEP_REASON_STOP;
    }
    if (s.faults & SUP_FLAG_MOTION_LIMIT) {
        return SWEEP_REASON_ACCEL_LIMIT;
    }
    bool sensor_bad = tick_sensor_at_rail();
#ifdef SUP_FLAG_SENSOR_FAULT
    sensor_bad = sensor_bad || (s.faults & SUP_FLAG_SENSOR_FAULT);
#endif
    if (sensor_bad) {
        return SWEEP_REASON_SENSOR;
    }
    return SWEEP_REASON_NONE;
}

/* Adds the lock-in's phasors now to the window's sums (one consistent
 * set, under the mask: the tick writes them). */
static void accumulate(void)
{
    tick_view v;
    tick_snapshot(&v);
    S.sum_s += v.dm_s;
    S.sum_c += v.dm_c;
    S.sum_u += v.du;
    S.n_sum++;
}

/* The window's mean phasors -> one point at frequency f_cHz. */
static void measure(uint32_t f_cHz, sweep_point *p)
{
    uint32_t tick_hz = tick_coeffs()->tick_hz;
    if (S.n_sum == 0) {
        accumulate();
    }
    int64_t n = (int64_t)S.n_sum;
    /* the means stay within int32, as each term */
    int64_t ms = S.sum_s / n, mc = S.sum_c / n, du = S.sum_u / n;
    S.sum_s = S.sum_c = S.sum_u = 0;
    S.n_sum = 0;
    /* |a| = |dm| / 32768 m/s^2 (8 LSB_A per m/s^2 * 2^-12: observer.c);
     * |v| = du / 4096000 V (2^-10 mV x 4): gain = |dm| * 125 / du m/s^2
     * per V, in 1e-6: |dm| * 125e6 / du (|dm| < 2^32: fits) */
    uint64_t mag = fx_isqrt64((uint64_t)(ms * ms) + (uint64_t)(mc * mc)); /* each < 2^62 */
    uint64_t g = du > 0 ? mag * 125000000u / (uint64_t)du : 0;
    p->f_cHz = (uint16_t)f_cHz;
    p->gain_u = g > 0xFFFFFFFFu ? 0xFFFFFFFFu : (uint32_t)g;
    /* dm = (sin, cos) components: the phase against the drive's sine,
     * plus the 3 periods of delay (sweep.h): 360 f 3 / tick_hz deg =
     * 1080 f_cHz / tick_hz cdeg */
    int32_t ph = sweep_atan2_cdeg(mc, ms);
    ph += (int32_t)((1080u * f_cHz + tick_hz / 2u) / tick_hz);
    p->phase_cdeg = (int16_t)wrap_cdeg(ph);
}

void sweep_poll(void)
{
    if (S.phase == SW_IDLE) {
        return;
    }
    uint32_t now = tick_count();
    if (S.phase == SW_ENDING) {
        sup_status s;
        sup_get_status(&s);
        bool off = s.state == SUP_IDLE || s.state == SUP_FAULT;
        if (off && S.quiet_until == 0) {
            S.quiet_until = now + SWEEP_QUIET_MS * ticks_per_ms();
        }
        /* the result once the drive is off and the lock-in has decayed
         * (the sensor check compares with the model again only then) */
        if ((off && S.quiet_until != 0 && deadline_reached(now, S.quiet_until)) ||
            deadline_reached(now, S.end_deadline)) {
            send_result();
            S.phase = SW_IDLE;
        }
        return;
    }
    uint8_t why = abort_reason();
    if (why != SWEEP_REASON_NONE) {
        finish(why);
        return;
    }
    if (!deadline_reached(now, S.due)) {
        if (deadline_reached(now, S.due - S.avg_ticks)) {
            accumulate();
        }
        return;
    }
    uint32_t f = S.f0 + S.next * S.step;
    measure(f, &S.pt[S.next]);
    send_point(&S.pt[S.next]);
    S.next++;
    S.res.points = (uint8_t)S.next;
    if (S.next >= S.n) {
        finish(SWEEP_REASON_NONE);
        return;
    }
    if (sup_sweep_step(f + S.step) != FW_OK) {
        /* the drive went away between the check and the step */
        uint8_t r = abort_reason();
        finish(r != SWEEP_REASON_NONE ? r : SWEEP_REASON_STOP);
        return;
    }
    S.due = tick_count() + S.ramp_ticks + S.dwell_ticks;
}
