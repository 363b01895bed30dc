/* gate.c - see gate.h. BACKGROUND only (divides). */
#include "firmware/app/gate.h"

#include "firmware/base/assert.h"
#include "firmware/store/config.h"
#include "firmware/tick/tick.h"
#include "hal/hal_time.h"

#define K_ONE           65536 /* k in Q16 */
#define STALE_MIN_US    10000000u
#define BRANCH_AGREE_SH 3          /* pairs beyond the bound agree within 1/8 */
#define GATE_MAX_TRAVEL 600000000u /* 10 min: beyond, a queued passage is history */

typedef struct {
    uint32_t t_us;
    int32_t dist_um; /* the model's distance then (uncorrected) */
} passage;

typedef struct {
    /* each sensor: its last leading edge, the gap before */
    uint32_t lead_us[2], gap_us[2];
    bool have_lead[2], lead_bad[2];
    int32_t lead_dist[2];
    /* GATE1 passages in the window (ring) */
    uint32_t ring[GATE_RING];
    uint32_t ring_n, ring_head;
    /* GATE2 passages waiting for GATE1 */
    passage pend[GATE_PENDING];
    uint32_t pend_n;
    /* measurement */
    uint32_t t_ref_us; /* last accepted travel time, 0 none */
    uint32_t last_pair_us;
    bool have_pair;
    int32_t v_cmm[GATE_BRANCH_PAIRS]; /* the last accepted pairs' speeds */
    uint32_t nb;                      /* consecutive pairs beyond the bound (judged each at its time) */
    uint32_t pitch_um;                /* measured */
    /* the correction */
    int32_t k_q16;
    int32_t k_cfg; /* the configuration's value as last written or read (0 none: below its range) */
    bool branch;
    const fw_coeffs *set;
    uint32_t passages[2], pairs, rejected;
} gate_state;

static gate_state S;

static int32_t model_dist_um(void)
{
    tick_view v;
    tick_snapshot(&v);
    return transport_distance_um(&v.est, tick_coeffs()->tick_hz);
}

/* The bound B in Q16 (permille 1000..3000: 65536..196608, 32 bits) and,
 * through lo, 1/B = floor(2^32 / B): 2^32 - 1 = q B + r gives q, one more
 * when r = B - 1 (B divides 2^32). */
static int32_t bounds(int32_t *lo)
{
    uint32_t b = (uint32_t)cfg_get(CFG_GATE_BOUND_PERMILLE) * 65536u / 1000u;
    uint32_t q = UINT32_MAX / b;
    *lo = (int32_t)(q + (UINT32_MAX - q * b == b - 1u));
    return (int32_t)b;
}

static int32_t clamp_k(int32_t k)
{
    int32_t lo, b = bounds(&lo);
    return k < lo ? lo : k > b ? b : k;
}

/* k (Q16) from and to 1/10000: gate_corr_e4 3333..30000 shifted is below
 * 2^31; k at most B (196608) times 10000 below 2^31 too */
static int32_t k_of_e4(int32_t e4)
{
    return clamp_k((int32_t)(((uint32_t)e4 << 16) / 10000u));
}

static uint32_t k_e4(void)
{
    return ((uint32_t)S.k_q16 * 10000u + K_ONE / 2) >> 16;
}

void gate_init(void)
{
    /* no set and no k yet: gate_poll takes both (k from the configuration) */
    S = (gate_state){0};
    gate_poll();
    io_set_consumer(gate_edge, 0);
}

static uint32_t pitch_in_use_um(void)
{
    uint32_t p = (uint32_t)cfg_get(CFG_RATE_PITCH_DMM) * 100u;
    return p ? p : S.pitch_um;
}

/* The expected travel time for a GATE1 passage gap_us after the last. */
static uint32_t expected_us(uint32_t gap_us, uint32_t d_um)
{
    uint32_t p = pitch_in_use_um();
    if (p && gap_us) {
        return (uint32_t)((uint64_t)gap_us * d_um / p);
    }
    if (S.t_ref_us) {
        return S.t_ref_us;
    }
    tick_view v;
    tick_snapshot(&v);
    int32_t est = gate_corrected(transport_speed_cmm_s(&v.est)); /* 0.01 mm/s */
    if (est <= 0) {
        return 0;
    }
    return (uint32_t)((uint64_t)d_um * 100000u / (uint32_t)est); /* um / (10 um/s) = 0.1 s ... in us */
}

static void accept(uint32_t t1, uint32_t travel, int32_t dd_um, uint32_t d_um, uint32_t gap)
{
    int32_t v = (int32_t)((uint64_t)d_um * 100000u / travel); /* 0.01 mm/s: um/us * 1e5 */
    /* r = d / dd, Q16, at most INT32_MAX / 4; the model standing (dd <= 0)
     * beyond any bound */
    uint64_t r64 = dd_um > 0 ? ((uint64_t)d_um << 16) / (uint32_t)dd_um : INT32_MAX / 4;
    int32_t r = r64 > INT32_MAX / 4 ? INT32_MAX / 4 : (int32_t)r64;
    for (unsigned i = GATE_BRANCH_PAIRS - 1; i > 0; i--) {
        S.v_cmm[i] = S.v_cmm[i - 1];
    }
    S.v_cmm[0] = v;
    uint32_t dt = S.have_pair ? t1 - S.last_pair_us : 0;
    S.have_pair = true;
    S.last_pair_us = t1;
    S.t_ref_us = travel;
    S.pairs++;
    if (gap && gap < 4u * travel) {
        /* the pitch the parts keep: speed x gap (EMA, 1/8) */
        uint32_t p = (uint32_t)((uint64_t)v * gap / 100000u);
        S.pitch_um = S.pitch_um ? S.pitch_um + (uint32_t)(((int32_t)p - (int32_t)S.pitch_um) / 8) : p;
    }
    /* k follows r (held within the bound) with the time constant: after a
     * pause (or at the first pair) by an eighth of the way only */
    uint32_t tau_us = (uint32_t)cfg_get(CFG_GATE_TAU_S) * 1000000u;
    if (dt == 0 || dt > tau_us) {
        dt = tau_us / 8u;
    }
    int32_t rc = clamp_k(r);
    int64_t step = ((int64_t)(rc - S.k_q16) * (int64_t)(dt / 1000u)) / (int64_t)(tau_us / 1000u);
    S.k_q16 = clamp_k((int32_t)(S.k_q16 + step));
    if (rc == r) {
        /* within the bound */
        S.branch = false;
        S.nb = 0;
        return;
    }
    /* beyond the bound: the gate's branch once the last pairs, all beyond,
     * agree */
    if (++S.nb < GATE_BRANCH_PAIRS) {
        return;
    }
    int32_t vmin = v, vmax = v;
    for (unsigned i = 1; i < GATE_BRANCH_PAIRS; i++) {
        vmin = S.v_cmm[i] < vmin ? S.v_cmm[i] : vmin;
        vmax = S.v_cmm[i] > vmax ? S.v_cmm[i] : vmax;
    }
    if (vmax - vmin <= vmax >> BRANCH_AGREE_SH) {
        S.branch = true;
    }
}

/* The oldest n queued GATE2 passages dropped. */
static void pend_drop(uint32_t n)
{
    S.pend_n -= n;
    for (uint32_t i = 0; i < S.pend_n; i++) {
        S.pend[i] = S.pend[i + n];
    }
}

/* A GATE1 passage judged free (its trailing edge within 3/4 of the gap):
 * pair it. */
static void pair(uint32_t t1, uint32_t gap, int32_t dist1)
{
    uint32_t d_um = (uint32_t)cfg_get(CFG_GATE_DIST_DMM) * 100u;
    uint32_t exp = d_um ? expected_us(gap, d_um) : 0;
    if (exp == 0) {
        S.rejected++;
        return;
    }
    uint32_t w = exp / 5u;
    if (gap && gap / 2u < w) {
        w = gap / 2u;
    }
    /* the best partner; the leading ones too old to pair any more */
    uint32_t best = GATE_PENDING, best_err = w, old = 0;
    for (uint32_t i = 0; i < S.pend_n; i++) {
        uint32_t travel = t1 - S.pend[i].t_us;
        if (old == i && travel > exp + w) {
            old++;
        }
        if ((int32_t)travel <= 0) {
            continue;
        }
        uint32_t err = travel > exp ? travel - exp : exp - travel;
        if (err < best_err) {
            best_err = err;
            best = i;
        }
    }
    if (best == GATE_PENDING) {
        pend_drop(old);
        S.rejected++;
        return;
    }
    /* the partner and the older ones dropped */
    passage got = S.pend[best];
    pend_drop(best + 1u);
    accept(t1, t1 - got.t_us, dist1 - got.dist_um, d_um, gap);
}

static void window_add(uint32_t t)
{
    S.ring[S.ring_head] = t;
    S.ring_head = (S.ring_head + 1u) % GATE_RING;
    if (S.ring_n < GATE_RING) {
        S.ring_n++;
    }
}

void gate_edge(void *ctx, const io_edge *e)
{
    (void)ctx;
    FW_ASSERT(e != 0);
    if (e->input > HAL_IO_IN_GATE2) {
        return;
    }
    unsigned g = e->input; /* 0 GATE1 (the end), 1 GATE2 */
    bool bad = (e->flags & IO_EDGE_LOST) != 0;
    if (e->level) {
        S.gap_us[g] = S.have_lead[g] ? e->t_us - S.lead_us[g] : 0;
        if (S.gap_us[g] > GATE_MAX_TRAVEL) {
            S.gap_us[g] = 0;
        }
        S.lead_us[g] = e->t_us;
        S.have_lead[g] = true;
        S.lead_bad[g] = bad;
        S.lead_dist[g] = model_dist_um();
        S.passages[g]++;
        if (g == 0) {
            window_add(e->t_us);
        }
        return;
    }
    if (!S.have_lead[g] || S.lead_bad[g] || bad) {
        return;
    }
    uint32_t dur = e->t_us - S.lead_us[g], gap = S.gap_us[g];
    if (gap && dur > gap * 3u / 4u) { /* 3 gap below 2^32: gap <= GATE_MAX_TRAVEL */
        /* blocked for most of the gap: parts standing, touching */
        if (g == 0) {
            S.rejected++;
        }
        return;
    }
    if (g == 1) {
        if (S.pend_n == GATE_PENDING) {
            pend_drop(1);
        }
        S.pend[S.pend_n++] = (passage){S.lead_us[1], S.lead_dist[1]};
        return;
    }
    pair(S.lead_us[0], gap, S.lead_dist[0]);
}

void gate_poll(void)
{
    if (tick_coeffs() != S.set) {
        /* a new coefficient set: its own model, no correction yet */
        S.set = tick_coeffs();
        S.k_q16 = K_ONE;
        S.branch = false;
        S.nb = 0;
        S.t_ref_us = 0;
    }
    int32_t kc = cfg_get(CFG_GATE_CORR_E4);
    if (kc != S.k_cfg) {
        /* written from outside: a restore, SetParam */
        S.k_cfg = kc;
        S.k_q16 = k_of_e4(kc);
    }
    S.k_q16 = clamp_k(S.k_q16); /* the bound may have changed */
    int32_t ke4 = (int32_t)k_e4();
    if (ke4 != S.k_cfg && cfg_set(CFG_GATE_CORR_E4, ke4) == FW_OK) {
        S.k_cfg = ke4;
    }
    uint32_t now = hal_time_us();
    uint32_t stale = 3u * S.t_ref_us > STALE_MIN_US ? 3u * S.t_ref_us : STALE_MIN_US;
    if (S.have_pair && now - S.last_pair_us > stale) {
        S.branch = false;
        S.have_pair = false;
        S.nb = 0;
    }
}

static int32_t branch_speed(void)
{
    int64_t sum = 0;
    for (unsigned i = 0; i < GATE_BRANCH_PAIRS; i++) {
        sum += S.v_cmm[i];
    }
    return (int32_t)(sum / GATE_BRANCH_PAIRS);
}

int32_t gate_corrected(int32_t model_cmm_s)
{
    if (S.branch) {
        return branch_speed();
    }
    return (int32_t)(((int64_t)model_cmm_s * S.k_q16) >> 16);
}

uint32_t gate_model_speed(uint32_t true_cmm_s)
{
    return (uint32_t)(((uint64_t)true_cmm_s << 16) / (uint32_t)S.k_q16);
}

bool gate_branch(void)
{
    return S.branch;
}

bool gate_measuring(void)
{
    return S.have_pair;
}

uint32_t gate_pairs(void)
{
    return S.pairs;
}

uint32_t gate_pitch_dmm(void)
{
    return pitch_in_use_um() / 100u;
}

uint32_t gate_count(uint32_t *last_us)
{
    if (last_us) {
        *last_us = S.lead_us[0];
    }
    return S.passages[0];
}

void gate_get(gate_status *s)
{
    FW_ASSERT(s != 0);
    *s = (gate_status){0};
    s->passages[0] = S.passages[0];
    s->passages[1] = S.passages[1];
    s->pairs = S.pairs;
    s->rejected = S.rejected;
    s->speed_cmm_s = S.have_pair ? S.v_cmm[0] : -1;
    s->pitch_dmm = gate_pitch_dmm();
    s->corr_e4 = k_e4();
    s->branch = S.branch;
    s->measuring = S.have_pair;
    /* parts per minute over the window */
    uint32_t now = hal_time_us(), n = 0, first = 0, last = 0;
    for (uint32_t i = 0; i < S.ring_n; i++) {
        uint32_t t = S.ring[(S.ring_head + GATE_RING - 1u - i) % GATE_RING];
        if (now - t > (uint32_t)GATE_WINDOW_S * 1000000u) {
            break;
        }
        if (n == 0) {
            last = t;
        }
        first = t;
        n++;
    }
    if (n >= 2 && last != first) {
        s->per_min_c = (uint32_t)((uint64_t)(n - 1u) * 6000000000ull / (last - first));
    }
}
