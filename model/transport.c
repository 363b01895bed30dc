/* transport.c - see transport.h. */
#include "model/transport.h"

#include <float.h>
#include <math.h>

#define PI 3.14159265358979323846

/* ------------------------------------------------------------------------
 * Safe steps. A lower bound of the function ahead is a polynomial; a step
 * is safe when the polynomial stays positive over it (then the function
 * can not reach zero before its end). Steps need not be the largest safe
 * ones, only safe and, near a root, close to it.
 * ---------------------------------------------------------------------- */

static double horner(const double *a, int deg, double x)
{
    double v = a[deg];
    for (int k = deg - 1; k >= 0; k--) {
        v = v * x + a[k];
    }
    return v;
}

static double horner_d(const double *a, int deg, double x)
{
    double v = deg * a[deg];
    for (int k = deg - 1; k >= 1; k--) {
        v = v * x + k * a[k];
    }
    return v;
}

static double ipow(double x, int n)
{
    double r = 1;
    for (; n > 0; n >>= 1, x *= x) {
        if (n & 1) {
            r *= x;
        }
    }
    return r;
}

/* Smallest positive root of c0 + b d + a d^2 (c0 > 0), or INFINITY. */
static double quad_root(double c0, double b, double a)
{
    double disc = b * b - 4 * a * c0;
    if (a < 0) {
        return 2 * c0 / (sqrt(disc) - b);
    }
    if (b >= 0 || disc < 0) {
        return INFINITY;
    }
    return 2 * c0 / (sqrt(disc) - b);
}

/* A safe step d <= dmax for c0 + c1 d + c2 d^2 - c3 d^3 (c3 >= 0), given it
 * is positive just after 0. On [0, D] the cubic is at least the quadratic
 * c0 + c1 d + (c2 - c3 D) d^2, whose first root, if below D, is safe; D is
 * tightened twice towards that root. Near a simple root the step converges
 * on it as the cubic itself would. */
static double safe_step(double c0, double c1, double c2, double c3, double dmax)
{
    if (!(c0 > 0)) {
        /* c0 = 0: work on the cubic divided by d */
        if (c1 > 0) {
            double r = quad_root(c1, c2, -c3);
            return fmin(dmax, r * (1 - 1e-12));
        }
        if (c2 > 0) {
            return c3 > 0 ? fmin(dmax, c2 / c3 * (1 - 1e-12)) : dmax;
        }
        return 0;
    }
    /* Start from a D near the root: the cubic is negative beyond the
     * largest of these terms' break-even points, and the quadratic part's
     * own root is usually close. */
    double D = dmax;
    if (c3 > 0) {
        double bound = fmax(cbrt(3 * c0 / c3), fmax(sqrt(3 * fabs(c1) / c3), 3 * fabs(c2) / c3));
        D = fmin(D, bound);
    }
    double rq = quad_root(c0, c1, c2);
    if (rq < D) {
        D = fmin(D, 1.5 * rq);
    }
    double best = 0;
    for (int k = 0; k < 4; k++) {
        double r = quad_root(c0, c1, c2 - c3 * D);
        if (r >= D) {
            return fmax(best, D); /* positive on all of [0, D] */
        }
        r *= 1 - 1e-12;
        if (r > best) {
            best = r;
        }
        D = 1.25 * r;
    }
    return best;
}

/* Largest step over which k + k' d - (j/2) d^2 > 0 (k > 0, j >= 0). */
static double safe_step2(double k, double kp, double j, double dmax)
{
    if (j <= 0) {
        return kp >= 0 ? dmax : fmin(dmax, k / -kp);
    }
    double disc = sqrt(kp * kp + 2 * j * k);
    double d = kp >= 0 ? (kp + disc) / j : 2 * k / (disc - kp);
    return fmin(dmax, d * (1 - 1e-13));
}

/* ------------------------------------------------------------------------
 * The first time in [t, t_end] at which f(t) <= 0 while f falls, for f with
 * |f''| <= j: a certified march with quadratic lower bounds. Returns a value
 * > t_end if there is none.
 * ---------------------------------------------------------------------- */
typedef void (*fn2)(const void *ctx, double t, double *f, double *fp, double *scale);

/* Zero to within rounding: the value's own rounding (16 eps of the size of
 * its terms) plus what the time's resolution (a few ulps of t) moves it. */
static double zero_tol(double scale, double slope, double t)
{
    return 16 * DBL_EPSILON * scale + 4 * DBL_EPSILON * fabs(t) * fabs(slope);
}

static double march_first_zero(fn2 fn, const void *ctx, double t, double t_end, double j)
{
    for (int it = 0; it < 100000; it++) {
        double f, fp, scale;
        fn(ctx, t, &f, &fp, &scale);
        double tol = zero_tol(scale, fp, t);
        double min_step = 64 * DBL_EPSILON * fmax(fabs(t), 1e-300);
        double step;
        if (f <= tol) {
            if (fp < 0) {
                return fmin(t + fmax(f, 0) / -fp, t_end);
            }
            /* touching zero while rising: not a crossing; creep past */
            step = min_step;
        } else {
            step = fmax(safe_step2(f, fp, j, t_end - t), 0);
        }
        if (t + step >= t_end) {
            if (t_end == t) {
                return t_end + 1;
            }
            fn(ctx, t_end, &f, &fp, &scale);
            if (f <= zero_tol(scale, fp, t_end) && fp < 0) {
                return t_end;
            }
            return t_end + 1;
        }
        if (step < min_step) {
            step = min_step;
        }
        t += step;
    }
    return t_end + 1;
}

/* ------------------------------------------------------------------------
 * The part engine.
 * ---------------------------------------------------------------------- */

void part_init(part_state *p, double t0, double g, double e, double alpha_rad, double t_tol)
{
    p->g = g;
    p->e = e;
    p->cot_alpha = cos(alpha_rad) / sin(alpha_rad);
    p->t_tol = t_tol;
    p->stage = PART_STICK;
    p->t = t0;
    p->gap = 0;
    p->w = 0;
    p->x_rel = 0;
    p->r_h = 0;
    p->fresh = 0;
    p->t_rest = -1;
    p->impacts = 0;
}

typedef struct {
    const platform_motion *m;
    double g;
} sep_ctx;

static void sep_fn(const void *vctx, double t, double *f, double *fp, double *scale)
{
    const sep_ctx *c = vctx;
    double d[4];
    c->m->eval(c->m, t, t, d);
    *f = c->g + d[2];
    *fp = d[3];
    *scale = c->g + fabs(d[2]);
}

static double find_separation(const part_state *p, const platform_motion *m, double t_end)
{
    if (m->next_separation) {
        return m->next_separation(m, p->t, t_end, p->g);
    }
    sep_ctx c = {m, p->g};
    /* Already pulled down faster than g: the contact would have to pull,
     * so the part leaves now, whatever the slope. A motion with steps in
     * z'' (the simulator's beam under a held voltage: each tick's step
     * moves z'' by the feedthrough) crosses -g at a step, where the slope
     * within the period may be rising; the march below finds only the
     * falling crossings within a period. */
    double f, fp, scale;
    sep_fn(&c, p->t, &f, &fp, &scale);
    if (f < -zero_tol(scale, fp, p->t)) {
        return p->t;
    }
    double j3, j4;
    m->bounds(m, p->t, t_end, &j3, &j4);
    return march_first_zero(sep_fn, &c, p->t, t_end, j4);
}

/* Moves the horizontal relative motion on from p->t to t (d from eval(p->t, t)). */
static void horizontal_to(part_state *p, double t, const double d[4])
{
    p->x_rel += p->r_h * (t - p->t) - p->cot_alpha * d[0];
    p->r_h -= p->cot_alpha * d[1];
}

/* The rebound tail after an impact at t with upward relative velocity u:
 * returns its end (rest) time, or -1 if it is not yet summable to t_tol or
 * the platform pulls away faster than g. d: platform state at t. */
static double rest_time(const part_state *p, double t, double u, const double d[4], double j4)
{
    double G0 = p->g + d[2]; /* effective gravity in the platform's frame */
    if (!(G0 > 0)) {
        return -1;
    }
    if (u <= 0) {
        return t;
    }
    double G1 = d[3], e = p->e;
    /* Flights 2u_k/G(t_k) with u_{k+1} = e u_k, to second order in u, G
     * varying linearly: T = 2u/(G0(1-e)) - (4/3) G1 u^2 / (G0^3 (1-e)^2). */
    double T1 = 2 * u / (G0 * (1 - e));
    double T = T1 - (4.0 / 3.0) * G1 * u * u / (G0 * G0 * G0 * (1 - e) * (1 - e));
    double err = T1 * T1 * T1 * (G1 * G1 / (G0 * G0) + j4 / G0);
    if (T > 0 && err <= p->t_tol && G0 + G1 * T > 0) {
        return t + T;
    }
    return -1;
}

/* The impact at t with relative velocity w (platform state d there). */
static int land(part_state *p, double t, double w, const double d[4], double j4, part_event *ev)
{
    double w_before = w < 0 ? w : 0;
    double u = -p->e * w_before;
    p->t = t;
    p->gap = 0;
    p->w = u;
    p->fresh = 2;
    p->launch_zpp = d[2];
    p->launch_zppp = d[3];
    p->impacts++;
    p->t_rest = rest_time(p, t, u, d, j4);
    ev->kind = PART_EV_IMPACT;
    ev->t = t;
    ev->rel_velocity = w_before;
    return 1;
}

/* A short rebound launched at ta with upward relative velocity u > 0,
 * solved on the Taylor polynomial of the platform motion. With the gap
 * h(s) = s Q(s) +- rem s^(K+1), both bounding polynomials Q -+ rem s^K are
 * shown strictly decreasing on [0, S] and negative at S, so each has one
 * root there and the first landing lies between them. Returns 1 with the
 * landing (*s_imp, relative velocity *w, platform state d) when the two
 * roots agree to rounding, else 0 with *s_safe: a step before which the gap
 * is certified positive (0 if the polynomial test does not apply). */
static int taylor_bounce(const part_state *p, const platform_motion *m, double ta, double u, double G0, double span,
                         double *s_imp, double *w, double d[4], double *s_safe)
{
    enum { K = PART_TAYLOR_ORDER };
    double c[K + 1], rem;
    *s_safe = 0;
    if (!(G0 > 0)) {
        return 0;
    }
    double S = fmin(span, 1.5 * 2 * u / G0); /* the flight lasts ~2u/G0 */
    m->taylor(m, ta, S, c, &rem);
    /* Q(s) = h(s) / s = u - (g/2 + c2) s - sum_{k>=3} c_k s^(k-1) */
    double q[K];
    q[0] = u;
    q[1] = -(0.5 * p->g + c[2]);
    for (int k = 3; k <= K; k++) {
        q[k - 1] = -c[k];
    }
    /* Q' <= q1 + sum_{j>=2} j |q_j| S^(j-1) + K rem S^(K-1) < 0 on [0, S]? */
    double slope = q[1], Sp = 1;
    for (int j = 2; j < K; j++) {
        slope += j * fabs(q[j]) * Sp * S;
        Sp *= S;
    }
    double SK1 = Sp * S; /* S^(K-1) */
    slope += K * rem * SK1;
    if (!(slope < 0)) {
        return 0;
    }
    double SK = SK1 * S; /* S^K */
    double QS = horner(q, K - 1, S);
    if (!(QS + rem * SK < 0)) {
        return 0; /* no landing within S */
    }
    /* The root of Q by Newton (Q falls monotonically), then the roots of
     * Q -+ rem s^K are certified within a few ulps either side of it. */
    double lo = 0, hi = S, x = fmin(2 * u / G0, S);
    for (int it = 0; it < 40; it++) {
        double f = horner(q, K - 1, x), df = horner_d(q, K - 1, x);
        if (f > 0) {
            lo = x;
        } else {
            hi = x;
        }
        if (f == 0) {
            break;
        }
        double nx = df < 0 ? x - f / df : 0.5 * (lo + hi);
        if (!(nx >= lo && nx <= hi)) {
            nx = 0.5 * (lo + hi);
        }
        int done = fabs(nx - x) <= 2 * DBL_EPSILON * x || hi - lo <= 2 * DBL_EPSILON * hi;
        x = nx;
        if (done) {
            break;
        }
    }
    double dq = horner_d(q, K - 1, x);
    double spread = rem * ipow(x, K) / -dq + 8 * DBL_EPSILON * x; /* root shift of Q -+ rem s^K */
    double sL = x - spread, sU = x + spread;
    if (!(horner(q, K - 1, sL) - rem * ipow(sL, K) > 0) || !(horner(q, K - 1, sU) + rem * ipow(sU, K) < 0)) {
        return 0;
    }
    *s_safe = sL;
    if (sU - sL > 32 * DBL_EPSILON * sU) {
        return 0;
    }
    double s = 0.5 * (sL + sU);
    /* platform relative to the launch tangent, from the polynomial */
    double d0 = 0, d1 = 0, d2 = 0, d3 = 0;
    for (int k = K; k >= 2; k--) {
        d0 = d0 * s + c[k];
        d1 = d1 * s + k * c[k];
        d2 = d2 * s + k * (k - 1) * c[k];
        d3 = k >= 3 ? d3 * s + k * (k - 1) * (k - 2) * c[k] : d3;
    }
    d[0] = d0 * s * s;
    d[1] = d1 * s;
    d[2] = d2;
    d[3] = d3;
    *s_imp = s;
    *w = u - p->g * s - d[1];
    return 1;
}

static int flight(part_state *p, const platform_motion *m, double t_end, part_event *ev)
{
    const double g = p->g;
    const double ta = p->t, h0 = p->gap, w0 = p->w, span = t_end - ta;
    double j3, j4, d[4];
    m->bounds(m, ta, t_end, &j3, &j4);
    double s = 0, s_ok = 0; /* gap certified positive on (0, s_ok] */
    int contact = 0;

    if (p->fresh) {
        /* the platform's state at the launch: kept from the landing, or
         * evaluated (after a separation) */
        if (p->fresh == 2) {
            d[0] = d[1] = 0;
            d[2] = p->launch_zpp;
            d[3] = p->launch_zppp;
        } else {
            m->eval(m, ta, ta, d);
        }
        p->fresh = 0;
        double hpp = -g - d[2], hppp = -d[3];
        if (w0 > 0 && m->taylor) {
            double s_imp, w_imp, s_safe;
            if (taylor_bounce(p, m, ta, w0, -hpp, span, &s_imp, &w_imp, d, &s_safe)) {
                double t_imp = ta + s_imp;
                horizontal_to(p, t_imp, d);
                return land(p, t_imp, w_imp, d, j4, ev);
            }
            s = s_safe > 0 ? s_safe : safe_step(0, w0, 0.5 * hpp, j3 / 6, span);
        } else if (w0 > 0) {
            s = safe_step(0, w0, 0.5 * hpp, j3 / 6, span);
        } else {
            /* Leaving with zero relative velocity (a separation, or a
             * landing with e = 0 where the platform pulls away): h'' is
             * zero up to rounding at a separation. Two certified starts:
             * h >= h'' s^2/2 - j3 s^3/6, and for h'' >= 0,
             * h >= h''' s^3/6 - j4 s^4/24. */
            if (hpp < 0 && hpp > -1e-9 * g) {
                hpp = 0;
            }
            double sa = hpp > 0 && j3 > 0 ? 3 * hpp / j3 * (1 - 1e-13) : 0;
            double sb = hpp >= 0 && hppp > 0 && j4 > 0 ? 2 * hppp / j4 : 0;
            s = fmin(span, fmax(sa, sb));
            if (!(s > 0)) {
                contact = 1; /* a graze: the part does not leave */
            }
        }
        s_ok = s;
    }

    double h = h0, hp = w0, hpp = 0;
    for (int it = 0; !contact; it++) {
        double t = ta + s;
        m->eval(m, ta, t, d);
        h = h0 + w0 * s - 0.5 * g * s * s - d[0];
        hp = w0 - g * s - d[1];
        hpp = -g - d[2];
        double scale = fabs(h0) + fabs(w0 * s) + 0.5 * g * s * s + fabs(d[0]);
        double tol = zero_tol(scale, hp, t);
        /* within rounding of the platform while rising from it (a rebound
         * a rounding error old, a window ending there) is no landing: a
         * landing closes the gap */
        if (h <= tol && !(hp > 0 && h >= -tol)) {
            contact = 1;
            break;
        }
        s_ok = s;
        double rem = span - s;
        if (rem <= 0) {
            break;
        }
        double step = safe_step(h, hp, 0.5 * hpp, j3 / 6, rem);
        if (step >= rem) {
            s = span;
            continue; /* evaluate at t_end; no contact before it */
        }
        if (ta + s + step == ta + s || it > 10000) {
            contact = 1;
            break;
        }
        s += step;
    }

    if (!contact) {
        /* no landing up to t_end: re-anchor there */
        horizontal_to(p, t_end, d);
        p->t = t_end;
        p->gap = h > 0 ? h : 0;
        p->w = hp;
        return 0;
    }

    /* Refine the landing. At rounding level one Taylor step is enough;
     * otherwise (a step that could not progress, or rounding that stepped
     * past the root) Newton, safeguarded by the bracket [s_ok, s]. */
    double s_imp = s;
    double scale_c = fabs(h0) + fabs(w0 * s) + 0.5 * g * s * s + fabs(d[0]);
    if (s > 0 && hp < 0 && h >= 0 && h <= zero_tol(scale_c, hp, ta + s)) {
        double ds = h / -hp;
        s_imp = s + ds;
        hp += hpp * ds;
    } else if (s > 0) {
        double lo = s_ok < s ? s_ok : s, hi = s;
        for (int k = 0; k < 8 && hp < 0; k++) {
            double ns = s_imp + h / -hp;
            if (!(ns >= lo && ns <= hi) && h < 0) {
                ns = 0.5 * (lo + hi);
            }
            if (ns > span) {
                ns = span;
            }
            if (ns == s_imp) {
                break;
            }
            s_imp = ns;
            m->eval(m, ta, ta + s_imp, d);
            h = h0 + w0 * s_imp - 0.5 * g * s_imp * s_imp - d[0];
            hp = w0 - g * s_imp - d[1];
            if (h > 0) {
                lo = s_imp;
            } else {
                hi = s_imp;
            }
            double scale = fabs(h0) + fabs(w0 * s_imp) + 0.5 * g * s_imp * s_imp + fabs(d[0]);
            if (fabs(h) <= zero_tol(scale, hp, ta + s_imp)) {
                break;
            }
        }
    } else {
        m->eval(m, ta, ta, d);
        hp = w0;
    }
    double t_imp = ta + s_imp;
    horizontal_to(p, t_imp, d);
    return land(p, t_imp, hp, d, j4, ev);
}

int part_advance(part_state *p, const platform_motion *m, double t_end, part_event *ev)
{
    ev->kind = PART_EV_NONE;
    ev->rel_velocity = 0;
    while (p->t < t_end) {
        if (p->stage == PART_STICK) {
            double ts = find_separation(p, m, t_end);
            if (ts > t_end) {
                p->t = t_end;
                return 0;
            }
            p->t = ts > p->t ? ts : p->t;
            p->stage = PART_FLIGHT;
            p->gap = 0;
            p->w = 0;
            p->r_h = 0;
            p->fresh = 1;
            p->t_rest = -1;
            p->impacts = 0;
            ev->kind = PART_EV_SEPARATION;
            ev->t = p->t;
            return 1;
        }
        if (p->t_rest >= 0) {
            /* in the summed rebound tail: the part is on the platform to
             * within t_tol; horizontally it still flies */
            double te = p->t_rest < t_end ? p->t_rest : t_end;
            double d[4];
            m->eval(m, p->t, te, d);
            horizontal_to(p, te, d);
            p->t = te;
            if (te < p->t_rest) {
                return 0;
            }
            p->stage = PART_STICK;
            p->gap = 0;
            p->w = 0;
            p->r_h = 0;
            p->t_rest = -1;
            ev->kind = PART_EV_REST;
            ev->t = te;
            return 1;
        }
        if (flight(p, m, t_end, ev)) {
            return 1;
        }
    }
    return 0;
}

/* ------------------------------------------------------------------------
 * The steady sinusoid.
 * ---------------------------------------------------------------------- */

/* sin x - x without cancellation for small x */
static double sin_minus_x(double x)
{
    if (fabs(x) < 0.25) {
        double x2 = x * x;
        return -x * x2 / 6 * (1 - x2 / 20 * (1 - x2 / 42 * (1 - x2 / 72 * (1 - x2 / 110 * (1 - x2 / 156)))));
    }
    return sin(x) - x;
}

static void sine_eval(const platform_motion *m, double r, double t, double d[4])
{
    sine_motion *s = m->ctx;
    /* The reference r stays fixed over a whole march: keep its sin/cos. */
    if (r != s->cache_r || !s->cache_ok) {
        double th = s->w * r + s->phase;
        s->cache_s = sin(th);
        s->cache_c = cos(th);
        s->cache_r = r;
        s->cache_ok = 1;
    }
    double sr = s->cache_s, cr = s->cache_c, ws = s->w * (t - r);
    double sh = sin(0.5 * ws), ch = cos(0.5 * ws);
    double cm1 = -2 * sh * sh;                                /* cos ws - 1, without cancellation */
    double sw = 2 * sh * ch;                                  /* sin ws */
    double smx = fabs(ws) < 0.25 ? sin_minus_x(ws) : sw - ws; /* sin ws - ws */
    d[0] = s->Z * (sr * cm1 + cr * smx);
    d[1] = s->Z * s->w * (cr * cm1 - sr * sw);
    double st = sr * (1 + cm1) + cr * sw, ct = cr * (1 + cm1) - sr * sw; /* sin, cos of th + ws */
    d[2] = -s->Z * s->w * s->w * st;
    d[3] = -s->Z * s->w * s->w * s->w * ct;
}

static void sine_bounds(const platform_motion *m, double t0, double t1, double *j3, double *j4)
{
    (void)t0;
    (void)t1;
    const sine_motion *s = m->ctx;
    double w3 = s->Z * s->w * s->w * s->w;
    *j3 = w3;
    *j4 = w3 * s->w;
}

/* Closed form: within each cycle z'' <= -g for sin(th) in [1/Gamma, ...],
 * entered at th_s = asin(1/Gamma) (falling acceleration). */
static double sine_next_separation(const platform_motion *m, double t, double t_end, double g)
{
    const sine_motion *s = m->ctx;
    double gamma = s->Z * s->w * s->w / g;
    if (!(gamma > 1)) {
        return t_end + 1 + fabs(t_end);
    }
    double ths = asin(1 / gamma);
    double th = s->w * t + s->phase;
    double k = floor((th - ths) / (2 * PI));
    double rel = th - ths - 2 * PI * k; /* in [0, 2 pi) */
    if (rel <= PI - 2 * ths) {
        return t; /* inside the window already: leave now */
    }
    double ts = (ths + 2 * PI * (k + 1) - s->phase) / s->w;
    return ts < t ? t : ts;
}

static void sine_taylor(const platform_motion *m, double r, double span, double *c, double *rem)
{
    (void)span;
    const sine_motion *s = m->ctx;
    double th = s->w * r + s->phase;
    double sr = sin(th), cr = cos(th);
    const double *a = s->taylor_scale; /* Z w^k / k! */
    for (int k = 0; k <= PART_TAYLOR_ORDER; k += 4) {
        c[k] = a[k] * sr;
        if (k + 1 <= PART_TAYLOR_ORDER) {
            c[k + 1] = a[k + 1] * cr;
        }
        if (k + 2 <= PART_TAYLOR_ORDER) {
            c[k + 2] = -a[k + 2] * sr;
        }
        if (k + 3 <= PART_TAYLOR_ORDER) {
            c[k + 3] = -a[k + 3] * cr;
        }
    }
    *rem = a[PART_TAYLOR_ORDER + 1];
}

void sine_motion_bind(platform_motion *m, sine_motion *s)
{
    m->taylor = sine_taylor;
    double a = s->Z;
    for (int k = 0; k <= PART_TAYLOR_ORDER + 1; k++) {
        s->taylor_scale[k] = a;
        a *= s->w / (k + 1);
    }
    s->cache_ok = 0;
    m->eval = sine_eval;
    m->bounds = sine_bounds;
    m->next_separation = sine_next_separation;
    m->ctx = s;
}

/* The settled speed for z = Z sin(w t) in any consistent units. */
static int steady(double Z, double w, double g, double cot_alpha, double e, transport_result *r)
{
    r->throw_number = Z * w * w / g;
    r->speed = 0;
    r->settled = 1;
    r->period_cycles = 1;
    r->impacts = 0;
    r->t_separation = r->t_first_impact = r->t_rest = 0;
    if (!(r->throw_number > 1)) {
        return 0; /* the part never leaves: exactly 0 */
    }
    sine_motion sm = {.Z = Z, .w = w, .phase = 0};
    platform_motion m;
    sine_motion_bind(&m, &sm);
    double period = 2 * PI / w;
    part_state p;
    part_init(&p, 0, g, e, atan2(1, cot_alpha), 1e-10 * period);
    enum { MAX_CYCLES = 10000 };
    double t_sep = -1;
    part_event ev;
    while (part_advance(&p, &m, MAX_CYCLES * period, &ev)) {
        if (ev.kind == PART_EV_SEPARATION) {
            t_sep = ev.t;
            r->t_separation = ev.t;
        } else if (ev.kind == PART_EV_IMPACT) {
            if (p.impacts == 1) {
                r->t_first_impact = ev.t;
            }
        } else if (ev.kind == PART_EV_REST) {
            r->t_rest = ev.t;
            r->impacts = p.impacts;
            double t_next = sine_next_separation(&m, ev.t, INFINITY, g);
            r->period_cycles = (int)lround((t_next - t_sep) / period);
            r->speed = p.x_rel / (t_next - t_sep);
            return 0;
        }
    }
    /* never rests: the horizontal velocity stays that of the separation */
    r->settled = 0;
    r->period_cycles = 0;
    r->impacts = p.impacts;
    r->speed = cot_alpha * Z * w * cos(w * t_sep);
    return 0;
}

int transport_steady(double amplitude_m, double f_hz, double alpha_rad, double e, double g, transport_result *r)
{
    return steady(amplitude_m * sin(alpha_rad), 2 * PI * f_hz, g, cos(alpha_rad) / sin(alpha_rad), e, r);
}

double transport_phi(double throw_number, double e)
{
    transport_result r;
    steady(throw_number, 1, 1, 1, e, &r);
    return r.speed;
}

typedef struct {
    const sine_motion *s;
    double cot_alpha, x_rel, target;
} cross_ctx;

/* f = target - x(t) for a part sticking to the platform */
static void cross_fn(const void *vctx, double t, double *f, double *fp, double *scale)
{
    const cross_ctx *c = vctx;
    double th = c->s->w * t + c->s->phase;
    double x = c->cot_alpha * c->s->Z * sin(th) + c->x_rel;
    *f = c->target - x;
    *fp = -c->cot_alpha * c->s->Z * c->s->w * cos(th);
    *scale = fabs(c->target) + fabs(x);
}

double transport_traverse(double amplitude_m, double f_hz, double alpha_rad, double e, double g, double length_m)
{
    double Z = amplitude_m * sin(alpha_rad), w = 2 * PI * f_hz;
    double cot = cos(alpha_rad) / sin(alpha_rad);
    if (!(Z * w * w / g > 1) || !(length_m > 0)) {
        return length_m > 0 ? INFINITY : 0;
    }
    sine_motion sm = {.Z = Z, .w = w, .phase = 0};
    platform_motion m;
    sine_motion_bind(&m, &sm);
    double period = 2 * PI / w;
    part_state p;
    part_init(&p, 0, g, e, alpha_rad, 1e-10 * period);
    const double t_max = 1e7 * period;
    double x_prev = 0, t_prev = 0;
    part_event ev;
    for (;;) {
        part_stage was = p.stage;
        double t0 = p.t;
        int got = part_advance(&p, &m, t_max, &ev);
        double x = cot * Z * sin(w * p.t) + p.x_rel;
        if (was == PART_STICK) {
            /* the part moved with the platform over [t0, p.t] */
            cross_ctx c = {&sm, cot, p.x_rel, length_m};
            double tc = march_first_zero(cross_fn, &c, t0, p.t, cot * Z * w * w);
            if (tc <= p.t) {
                return tc;
            }
        } else if (x >= length_m) {
            /* airborne the part moves uniformly */
            return t_prev + (length_m - x_prev) * (p.t - t_prev) / (x - x_prev);
        }
        if (!got) {
            return INFINITY;
        }
        x_prev = x;
        t_prev = p.t;
    }
}

int transport_trajectory(double amplitude_m, double f_hz, double alpha_rad, double e, double g, double t_from,
                         double t_to, int n, transport_sample *out)
{
    double Z = amplitude_m * sin(alpha_rad), w = 2 * PI * f_hz;
    double cot = cos(alpha_rad) / sin(alpha_rad);
    sine_motion sm = {.Z = Z, .w = w, .phase = 0};
    platform_motion m;
    sine_motion_bind(&m, &sm);
    part_state p;
    part_init(&p, 0, g, e, alpha_rad, 1e-10 * 2 * PI / w);
    int impacts = 0;
    part_event ev;
    for (int k = 0; k < n; k++) {
        double t = t_from + (t_to - t_from) * k / (n - 1);
        while (part_advance(&p, &m, t, &ev)) {
            if (ev.kind == PART_EV_IMPACT && ev.t >= t_from) {
                impacts++;
            }
        }
        double th = w * t;
        transport_sample *o = &out[k];
        o->t = t;
        o->z_platform = Z * sin(th);
        o->z_part = o->z_platform + p.gap;
        o->az_platform = -Z * w * w * sin(th);
        o->x_platform = cot * Z * sin(th);
        o->x_part = o->x_platform + p.x_rel;
        o->vx_part = cot * Z * w * cos(th) + p.r_h;
        o->stage = p.stage;
    }
    return impacts;
}
