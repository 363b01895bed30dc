/* codegen.c - see codegen.h. */
#include "model/codegen.h"

#include <complex.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "firmware/store/coeff_bounds.h"
#include "model/beam.h"
#include "model/modal.h"
#include "model/transport.h"

#define PI 3.14159265358979323846

static const double LSB_Y = 3.637978807091713e-12; /* 2^-38 m */
static const double LSB_A = 2.44140625e-04;        /* 2^-12 m/s^2 */
static const double LSB_E = 1.52587890625e-05;     /* 2^-16 m/s^2: the innovation for the gains */

void codegen_default_options(codegen_options *o)
{
    o->tick_hz = 40000;
    /* default accelerometer: 4 counts per m/s^2, 1 count rms noise plus
     * quantization: sqrt(1 + 1/12) / 4 */
    o->sensor_noise_m_s2 = 0.26;
    /* the model's error as an input-equivalent voltage: 1 V rms. Larger
     * makes the gains chase the sensor's noise (the lock-in's kappa, not
     * these gains, takes out a steady model error: observer.h) */
    o->process_noise_V = 1.0;
    o->gamma_max = 8.0;
    o->f_ref_hz = 500.0;
}

static int fit32(double v, int32_t *out, const char *what, char *err, size_t errlen)
{
    double r = nearbyint(v);
    if (!(r >= -2147483648.0 && r <= 2147483647.0)) {
        snprintf(err, errlen, "codegen: %s = %.6g does not fit int32", what, v);
        return -1;
    }
    *out = (int32_t)r;
    return 0;
}

/* P C' into PC, and returns the innovation variance C P C' + R. */
static double innovation(int n, const double P[8][8], const double C[8], double R, double PC[8])
{
    double s = R;
    for (int i = 0; i < n; i++) {
        PC[i] = 0;
        for (int j = 0; j < n; j++) {
            PC[i] += P[i][j] * C[j];
        }
        s += C[i] * PC[i];
    }
    return s;
}

/* Steady-state Kalman filter for x+ = A x + B u + w, y = C x + D u + v:
 * iterates the Riccati recursion of the a-priori covariance to a fixed
 * point and returns the a-posteriori gain L = P C' / (C P C' + R). */
static int kalman(int n, const double A[8][8], const double B[8], const double C[8], double q_u, double q_x, double R,
                  double L[8])
{
    double P[8][8] = {{0}}, T[8][8], PC[8];
    for (int i = 0; i < n; i++) {
        P[i][i] = q_x;
    }
    for (int it = 0; it < 200000; it++) {
        /* measurement update: M = P - P C' C P / s */
        double s = innovation(n, P, C, R, PC);
        double M[8][8];
        for (int i = 0; i < n; i++) {
            for (int j = 0; j < n; j++) {
                M[i][j] = P[i][j] - PC[i] * PC[j] / s;
            }
        }
        /* time update: P' = A M A' + q_u B B' + q_x I */
        for (int i = 0; i < n; i++) {
            for (int j = 0; j < n; j++) {
                T[i][j] = 0;
                for (int k = 0; k < n; k++) {
                    T[i][j] += A[i][k] * M[k][j];
                }
            }
        }
        double change = 0, size = 0;
        for (int i = 0; i < n; i++) {
            for (int j = 0; j < n; j++) {
                double v = q_u * B[i] * B[j] + (i == j ? q_x : 0);
                for (int k = 0; k < n; k++) {
                    v += T[i][k] * A[j][k];
                }
                change = fmax(change, fabs(v - P[i][j]));
                size = fmax(size, fabs(v));
                P[i][j] = v;
            }
        }
        if (change <= 1e-13 * size && it > 10) {
            break;
        }
    }
    double s = innovation(n, P, C, R, PC);
    for (int i = 0; i < n; i++) {
        L[i] = PC[i] / s;
    }
    return 0;
}

/* v within [lo, hi] (coeff_bounds.h, the firmware check's ranges), else
 * an error naming the field and its range */
static int bounded(int64_t v, int64_t lo, int64_t hi, const char *what, int mode, char *err, size_t errlen)
{
    if (v >= lo && v <= hi) {
        return 0;
    }
    if (mode >= 0) {
        snprintf(err, errlen, "codegen: mode %d's %s = %lld outside the firmware's range %lld..%lld", mode + 1, what,
                 (long long)v, (long long)lo, (long long)hi);
    } else {
        snprintf(err, errlen, "codegen: %s = %lld outside the firmware's range %lld..%lld", what, (long long)v,
                 (long long)lo, (long long)hi);
    }
    return -1;
}

/* The bands within coeff_bounds.h's (the check's, coeff_blob.c). */
static int bands_within_bounds(const codegen_bands *b, int32_t f_ref, int32_t g2max, char *err, size_t errlen)
{
    if (b->n_steps == 0) {
        return 0;
    }
    int32_t last = b->f_first_cHz + b->f_step_cHz * (int32_t)(b->n_steps - 1);
    if (bounded(b->n_steps, 1, COEFF_BAND_STEPS_MAX, "band steps", -1, err, errlen) ||
        bounded(b->f_first_cHz, COEFF_FREF_MIN, f_ref, "band frequency", -1, err, errlen) ||
        bounded(last, COEFF_FREF_MIN, f_ref, "band frequency", -1, err, errlen) ||
        bounded(b->restitution_q15, COEFF_E_MIN, COEFF_E_MAX, "band restitution", -1, err, errlen)) {
        return -1;
    }
    for (unsigned k = 0; k < b->n_steps; k++) {
        for (int j = 0; j < CG_BAND_SLOTS && b->band[k][j].kind != 0; j++) {
            const codegen_band *x = &b->band[k][j];
            if (bounded(x->lo_g2_q16, COEFF_BAND_G2_MIN, x->hi_g2_q16 - 1, "band", -1, err, errlen) ||
                bounded(x->hi_g2_q16, x->lo_g2_q16 + 1, g2max, "band", -1, err, errlen)) {
                return -1;
            }
        }
    }
    return 0;
}

/* The set within every range the firmware's check applies
 * (firmware/store/coeff_bounds.h): a set the generator writes is one the
 * firmware accepts (the corrected loop's stability is the check's own). */
static int within_bounds(const codegen_coeffs *c, char *err, size_t errlen)
{
    for (unsigned r = 0; r < c->n_modes; r++) {
        const codegen_mode *m = &c->mode[r];
        int mi = (int)r;
        int64_t bmin1 = r == 0 ? COEFF_B1_MODE0_ABS_MIN : 0, bmin2 = r == 0 ? COEFF_B2_MODE0_ABS_MIN : 0;
        int64_t kpw = -(int64_t)(((uint64_t)(uint32_t)m->w * (uint32_t)m->w) >> 34);
        if (bounded(llabs(m->b1), bmin1, COEFF_B_ABS_MAX, "|b1|", mi, err, errlen) ||
            bounded(llabs(m->b2), bmin2, COEFF_B_ABS_MAX, "|b2|", mi, err, errlen) ||
            bounded(m->w, COEFF_W_MIN, COEFF_W_MAX, "w", mi, err, errlen) ||
            bounded(m->kp, kpw - COEFF_KP_TOL, kpw + COEFF_KP_TOL, "kp", mi, err, errlen) ||
            bounded(m->kq,
                    -2LL * COEFF_ZETA_MAX * llabs(m->kp) > COEFF_KQ_MIN ? -2LL * COEFF_ZETA_MAX * llabs(m->kp)
                                                                        : COEFF_KQ_MIN,
                    0, "kq", mi, err, errlen) ||
            bounded(m->lp, -COEFF_L_ABS_MAX, COEFF_L_ABS_MAX, "lp", mi, err, errlen) ||
            bounded(m->lq, -COEFF_L_ABS_MAX, COEFF_L_ABS_MAX, "lq", mi, err, errlen)) {
            return -1;
        }
    }
    if (bounded(c->cl_q30, COEFF_CL_MIN, COEFF_CL_MAX, "cl", -1, err, errlen) ||
        bounded(c->sin_alpha_q30, COEFF_SIN_MIN, COEFF_SIN_MAX, "sin_alpha", -1, err, errlen) ||
        bounded(c->g_lsb_a, COEFF_G_MIN, COEFF_G_MAX, "g", -1, err, errlen) ||
        bounded(c->restitution_q15, COEFF_E_MIN, COEFF_E_MAX, "restitution", -1, err, errlen) ||
        bounded(c->resonance_cHz, COEFF_RES_MIN, c->f_ref_cHz, "resonance", -1, err, errlen) ||
        bounded(c->kw_ref_q24, COEFF_KW_MIN, COEFF_KW_MAX, "kw_ref", -1, err, errlen) ||
        bounded(c->f_ref_cHz, COEFF_FREF_MIN, 50LL * c->tick_hz, "f_ref", -1, err, errlen) ||
        bounded(c->gamma2_max_q16, COEFF_G2MAX_MIN, COEFF_G2MAX_MAX, "gamma2_max", -1, err, errlen) ||
        bounded(c->v_ref_um_s_q16, COEFF_VREF_MIN, COEFF_VREF_MAX, "v_ref", -1, err, errlen)) {
        return -1;
    }
    for (int i = 0; i < CG_RESP_SIZE; i++) {
        if (bounded(c->resp[i][0], -COEFF_RESP_ABS_MAX, COEFF_RESP_ABS_MAX, "resp", -1, err, errlen) ||
            bounded(c->resp[i][1], -COEFF_RESP_ABS_MAX, COEFF_RESP_ABS_MAX, "resp", -1, err, errlen)) {
            return -1;
        }
    }
    for (int i = 0; i < CG_PHI_SIZE; i++) {
        if (bounded(c->phi[i], 0, COEFF_PHI_MAX, "phi", -1, err, errlen)) {
            return -1;
        }
    }
    return bands_within_bounds(&c->bands, c->f_ref_cHz, c->gamma2_max_q16, err, errlen);
}

/* The speed table Phi(sqrt(G2)), G2 uniform in 1..g2max, Q8.24: a pure
 * function of g2max and e (~0.3 s: the throws whose part never comes to
 * rest are followed for 10 000 cycles), so the last table is kept and
 * handed out again for the same two numbers (bit for bit: a test, a fit or
 * a commissioning run generates many sets on one part). 1, or 0 with err
 * set (nothing kept). Host tools are single-threaded. */
static struct {
    int valid;
    double g2max, e;
    uint32_t phi[CG_PHI_SIZE];
} phi_last;

void codegen_phi_known(double g2max, double e, const uint32_t *phi)
{
    memcpy(phi_last.phi, phi, sizeof phi_last.phi);
    phi_last.g2max = g2max;
    phi_last.e = e;
    phi_last.valid = 1;
}

static int phi_table(double g2max, double e, uint32_t *phi, char *err, size_t errlen)
{
    /* the same two numbers (a NaN never matches: computed again) */
    if (phi_last.valid && phi_last.g2max == g2max && phi_last.e == e) {
        memcpy(phi, phi_last.phi, sizeof phi_last.phi);
        return 1;
    }
    phi_last.valid = 0;
    for (int i = 0; i < CG_PHI_SIZE; i++) {
        double G2 = 1 + (g2max - 1) * i / (CG_PHI_SIZE - 1);
        double v = transport_phi(sqrt(G2), e);
        double q = nearbyint(v * 16777216.0);
        if (!(q >= 0 && q < 4294967296.0)) {
            snprintf(err, errlen, "codegen: Phi(%.4g) = %.6g out of Q8.24", sqrt(G2), v);
            return 0;
        }
        phi_last.phi[i] = (uint32_t)q;
    }
    phi_last.g2max = g2max;
    phi_last.e = e;
    phi_last.valid = 1;
    memcpy(phi, phi_last.phi, sizeof phi_last.phi);
    return 1;
}

int codegen_compute(const feeder_params *p, const codegen_options *o, codegen_coeffs *c, codegen_report *rep, char *err,
                    size_t errlen)
{
    memset(c, 0, sizeof *c);
    codegen_report local;
    if (!rep) {
        rep = &local;
    }
    memset(rep, 0, sizeof *rep);
    if (!(o->tick_hz >= 20000 && o->tick_hz <= 50000)) {
        snprintf(err, errlen, "codegen: tick rate %.6g Hz outside 20000..50000", o->tick_hz);
        return -1;
    }
    if (!(o->sensor_noise_m_s2 > 0) || !(o->process_noise_V > 0) || !(o->gamma_max > 1.5) || !(o->f_ref_hz > 0)) {
        snprintf(err, errlen, "codegen: bad options");
        return -1;
    }
    beam_model b;
    if (beam_build(p, 0, &b)) {
        snprintf(err, errlen, "codegen: the beam model has no solution");
        return -1;
    }
    int n = b.n < CG_MAX_MODES ? b.n : CG_MAX_MODES;
    /* A mode whose omega does not fit the firmware's w format (below
     * 2^(31 - CG_W_SHIFT) rad/s, 10.4 kHz) is left out, with the modes above
     * it: on a stiff feeder (a first mode near 400 Hz) the third lies
     * there, over-damped, and adds (f / f_r)^2 ~ 0.1 % at a drive
     * frequency f, far less than the fit's error. The first always stays. */
    while (n > 1 && !(ldexp(b.omega[n - 1], CG_W_SHIFT) < 2147483647.0)) {
        n--;
    }
    rep->dropped_modes = (b.n < CG_MAX_MODES ? b.n : CG_MAX_MODES) - n;
    double h = 1 / o->tick_hz;
    c->tick_hz = (uint32_t)o->tick_hz;
    c->n_modes = (uint32_t)n;

    /* Modal ZOH in the normalised (p, q) coordinates. */
    double A[8][8] = {{0}}, B[8] = {0}, Cm[8] = {0}, D = 0;
    double wv[CG_MAX_MODES] = {0}, kpv[CG_MAX_MODES] = {0}, kqv[CG_MAX_MODES] = {0};
    for (int r = 0; r < n; r++) {
        double w = b.omega[r], z = b.zeta[r], cr = b.modal_tip[r];
        modal_mode m = {w, z, b.modal_force[r]};
        modal_zoh zh = modal_zoh_make(&m, h);
        double a11 = zh.a11, a12 = zh.a12 * w, a21 = zh.a21 / w, a22 = zh.a22;
        double b1 = cr * zh.b1, b2 = cr * zh.b2 / w; /* m per V */
        A[2 * r][2 * r] = a11;
        A[2 * r][2 * r + 1] = a12;
        A[2 * r + 1][2 * r] = a21;
        A[2 * r + 1][2 * r + 1] = a22;
        B[2 * r] = b1;
        B[2 * r + 1] = b2;
        Cm[2 * r] = -w * w; /* accel = -w^2 p - 2 zeta w^2 q + D u */
        Cm[2 * r + 1] = -2 * z * w * w;
        D += cr * b.modal_force[r];
        codegen_mode *cm = &c->mode[r];
        const double q31 = 2147483648.0;
        if (fit32(a11 * q31, &cm->a11, "A", err, errlen) || fit32(a12 * q31, &cm->a12, "A", err, errlen) ||
            fit32(a21 * q31, &cm->a21, "A", err, errlen) || fit32(a22 * q31, &cm->a22, "A", err, errlen) ||
            fit32(ldexp(b1 / 1000 / LSB_Y * q31, -CG_U_SHIFT), &cm->b1, "B", err, errlen) ||
            fit32(ldexp(b2 / 1000 / LSB_Y * q31, -CG_U_SHIFT), &cm->b2, "B", err, errlen)) {
            return -1;
        }
        wv[r] = w;
        kpv[r] = Cm[2 * r] * LSB_Y / LSB_A;
        kqv[r] = Cm[2 * r + 1] * LSB_Y / LSB_A;
        rep->omega[r] = w;
        rep->zeta[r] = z;
        rep->c[r] = cr;
    }
    /* A higher mode whose damping term does not fit the kq format (a
     * heavily damped feeder: from a first-mode zeta near 0.13 the third
     * mode is over-damped, zeta above 1, kq beyond 2^31) or the firmware's
     * ranges (coeff_bounds.h: zeta at most COEFF_ZETA_MAX) is left out with
     * the modes above it, as one above the w format: over-damped, it adds
     * its static share (f / f_r)^2 (under 1 % at a drive frequency) and
     * nothing resonant. The first always stays (its failure is an error). */
    for (int r = 1; r < n; r++) {
        double kq_fx = ldexp(kqv[r], CG_K_SHIFT), kp_fx = ldexp(kpv[r], CG_K_SHIFT);
        if (!(kq_fx >= COEFF_KQ_MIN) || !(fabs(kq_fx) <= 2.0 * COEFF_ZETA_MAX * fabs(kp_fx))) {
            for (int k = r; k < n; k++) {
                D -= b.modal_tip[k] * b.modal_force[k];
                memset(&c->mode[k], 0, sizeof c->mode[k]);
            }
            rep->dropped_modes += n - r;
            n = r;
            c->n_modes = (uint32_t)n;
            break;
        }
    }
    double kdv = D / 1000 / LSB_A; /* LSB_A per mV */
    for (int r = 0; r < n; r++) {
        if (fit32(ldexp(wv[r], CG_W_SHIFT), &c->mode[r].w, "w", err, errlen) ||
            fit32(ldexp(kpv[r], CG_K_SHIFT), &c->mode[r].kp, "kp", err, errlen) ||
            fit32(ldexp(kqv[r], CG_K_SHIFT), &c->mode[r].kq, "kq", err, errlen)) {
            return -1;
        }
    }
    if (fit32(ldexp(kdv, CG_KD_SHIFT - CG_U_SHIFT), &c->kd, "kd", err, errlen)) {
        return -1;
    }

    /* Steady-state Kalman gains for the accelerometer. */
    double L[8];
    double R = o->sensor_noise_m_s2 * o->sensor_noise_m_s2;
    double qu = o->process_noise_V * o->process_noise_V;
    kalman(2 * n, A, B, Cm, qu, 1e-24, R, L);
    double lv[2 * CG_MAX_MODES];
    for (int i = 0; i < 2 * n; i++) {
        lv[i] = L[i] * LSB_E / LSB_Y; /* LSB_Y per 2^-16 m/s^2 */
        rep->kalman_gain[i] = L[i];
    }
    for (int r = 0; r < n; r++) {
        if (fit32(ldexp(lv[2 * r], CG_L_SHIFT), &c->mode[r].lp, "lp", err, errlen) ||
            fit32(ldexp(lv[2 * r + 1], CG_L_SHIFT), &c->mode[r].lq, "lq", err, errlen)) {
            return -1;
        }
    }

    /* C L, for the corrected acceleration without a second evaluation */
    double cl = 0;
    for (int i = 0; i < 2 * n; i++) {
        cl += Cm[i] * L[i];
    }
    if (fit32(cl * 1073741824.0, &c->cl_q30, "cl", err, errlen)) {
        return -1;
    }

    /* The observer's steady response, command -> predicted acceleration at
     * the tick, exactly as its update runs: x_k+1 = A x_k + B cmd_k-1,
     * a_k = C x_k + D cmd_k-2. With cmd_k = Im(U e^{jk theta}), theta = w h:
     * H = C (e^{j theta} I - A)^-1 B e^{-j theta} + D e^{-2j theta}. */
    c->resp_step_cHz = (int32_t)nearbyint(o->f_ref_hz * 100 / (CG_RESP_SIZE - 1));
    for (int i = 0; i < CG_RESP_SIZE; i++) {
        double th = 2 * PI * (i * c->resp_step_cHz / 100.0) * h;
        double complex z = cexp(I * th), H = D * cexp(-2 * I * th);
        for (int r = 0; r < n; r++) {
            double a11 = A[2 * r][2 * r], a12 = A[2 * r][2 * r + 1], a21 = A[2 * r + 1][2 * r],
                   a22 = A[2 * r + 1][2 * r + 1];
            double complex det = (z - a11) * (z - a22) - a12 * a21;
            double complex x1 = ((z - a22) * B[2 * r] + a12 * B[2 * r + 1]) / det;
            double complex x2 = (a21 * B[2 * r] + (z - a11) * B[2 * r + 1]) / det;
            H += (Cm[2 * r] * x1 + Cm[2 * r + 1] * x2) / z;
        }
        /* the lock-in sees the mean of the last CG_LOCKIN_AVG samples,
         * a_(k-j) = Im(H U e^{j(k-j) theta}): H times the mean of e^{-j i theta} */
        double complex avg = 0;
        for (int j = 0; j < CG_LOCKIN_AVG; j++) {
            avg += cexp(-I * (double)j * th);
        }
        H *= avg / CG_LOCKIN_AVG;
        /* m/s^2 per V -> LSB_A per mV, Q16.16 */
        double k = 1 / LSB_A / 1000 * 65536;
        if (fit32(creal(H) * k, &c->resp[i][0], "resp", err, errlen) ||
            fit32(cimag(H) * k, &c->resp[i][1], "resp", err, errlen)) {
            return -1;
        }
    }

    /* Geometry, the part, the resonance. */
    double sa = sin(p->alpha_rad), cot = cos(p->alpha_rad) / sa, g = p->gravity_m_s2;
    rep->resonance_hz = beam_resonance_hz(&b);
    if (fit32(sa * 1073741824.0, &c->sin_alpha_q30, "sin_alpha", err, errlen) ||
        fit32(g / LSB_A, &c->g_lsb_a, "g", err, errlen) ||
        fit32(p->restitution * 32768.0, &c->restitution_q15, "e", err, errlen) ||
        fit32(rep->resonance_hz * 100, &c->resonance_cHz, "resonance", err, errlen)) {
        return -1;
    }

    /* Gamma^2 scaling at f_ref: K = w^4 sin^2(alpha) / g^2, kw = K * 2^-8. */
    double wr = 2 * PI * o->f_ref_hz;
    double K = pow(wr, 4) * sa * sa / (g * g);
    if (fit32(K / 256.0, &c->kw_ref_q24, "kw_ref", err, errlen) ||
        fit32(o->f_ref_hz * 100, &c->f_ref_cHz, "f_ref", err, errlen)) {
        return -1;
    }

    /* The speed table, uniform in Gamma^2 (finer in Gamma where Phi is
     * most jagged, at high Gamma). */
    double g2max = o->gamma_max * o->gamma_max;
    if (fit32(g2max * 65536, &c->gamma2_max_q16, "gamma2_max", err, errlen) ||
        fit32(floor((CG_PHI_SIZE - 1) / (g2max - 1) * 65536), &c->phi_index_scale, "phi_scale", err, errlen) ||
        fit32(g * cot / wr * 1e6 * 65536, &c->v_ref_um_s_q16, "v_ref", err, errlen)) {
        return -1;
    }
    if (!phi_table(g2max, p->restitution, c->phi, err, errlen)) {
        return -1;
    }
    c->phi_g2max = g2max;
    c->phi_e = p->restitution;
    for (int i = 0; i <= CG_SINE_SIZE; i++) {
        c->sine[i] = (int16_t)nearbyint(32767.0 * sin(2 * PI * i / CG_SINE_SIZE));
    }
    return within_bounds(c, err, errlen);
}

int codegen_add_bands(const feeder_params *p, const bands_options *o, codegen_coeffs *c, char *err, size_t errlen)
{
    if (bands_compute(p, o, c->gamma2_max_q16, c->f_ref_cHz / 100.0, &c->bands, err, errlen) ||
        bands_within_bounds(&c->bands, c->f_ref_cHz, c->gamma2_max_q16, err, errlen)) {
        memset(&c->bands, 0, sizeof c->bands);
        return -1;
    }
    return 0;
}

int codegen_write_header(FILE *f, const codegen_coeffs *c, const char *note)
{
    fprintf(f, "/* Generated by feeder-model codegen: do not edit.\n * %s */\n", note ? note : "");
    fprintf(f, "#ifndef FEEDER_COEFFS_GEN_H\n#define FEEDER_COEFFS_GEN_H\n\n");
    fprintf(f, "#define FEEDER_GEN_TICK_HZ %lu\n#define FEEDER_GEN_N_MODES %lu\n\n", (unsigned long)c->tick_hz,
            (unsigned long)c->n_modes);
    /* the speed table's g2max and e, exact (codegen_phi_known) */
    fprintf(f, "#define FEEDER_GEN_PHI_G2MAX %a\n#define FEEDER_GEN_PHI_E %a\n\n", c->phi_g2max, c->phi_e);
    /* the speed table alone too: a host tool that links no firmware takes
     * it (codegen_phi_known); FEEDER_COEFFS_INIT's .phi is this */
    fprintf(f, "#define FEEDER_GEN_PHI_INIT {");
    for (int i = 0; i < CG_PHI_SIZE; i++) {
        fprintf(f, "%s%luu%s", i ? "," : "", (unsigned long)c->phi[i],
                (i % 8 == 7 && i + 1 < CG_PHI_SIZE) ? " \\\n      " : "");
    }
    fprintf(f, "}\n\n");
    fprintf(f, "#define FEEDER_COEFFS_INIT { \\\n");
    fprintf(f, "    .tick_hz = %lu, .n_modes = %lu, \\\n", (unsigned long)c->tick_hz, (unsigned long)c->n_modes);
    fprintf(f, "    .mode = {");
    for (unsigned r = 0; r < c->n_modes; r++) {
        const codegen_mode *m = &c->mode[r];
        fprintf(f,
                "%s{.a11 = %ld, .a12 = %ld, .a21 = %ld, .a22 = %ld, .b1 = %ld, .b2 = %ld, \\\n"
                "      .w = %ld, .kp = %ld, .kq = %ld, .lp = %ld, .lq = %ld}",
                r ? ", \\\n     " : "", (long)m->a11, (long)m->a12, (long)m->a21, (long)m->a22, (long)m->b1,
                (long)m->b2, (long)m->w, (long)m->kp, (long)m->kq, (long)m->lp, (long)m->lq);
    }
    fprintf(f, "}, \\\n    .kd = %ld", (long)c->kd);
    fprintf(f, ", .cl_q30 = %ld, \\\n", (long)c->cl_q30);
    fprintf(f, "    .resp_step_cHz = %ld, .resp = {", (long)c->resp_step_cHz);
    for (int i = 0; i < CG_RESP_SIZE; i++) {
        fprintf(f, "%s{%ld,%ld}%s", i ? "," : "", (long)c->resp[i][0], (long)c->resp[i][1],
                (i % 6 == 5 && i + 1 < CG_RESP_SIZE) ? " \\\n      " : "");
    }
    fprintf(f, "}, \\\n");
    fprintf(f, "    .sin_alpha_q30 = %ld, .g_lsb_a = %ld, .restitution_q15 = %ld, .resonance_cHz = %ld, \\\n",
            (long)c->sin_alpha_q30, (long)c->g_lsb_a, (long)c->restitution_q15, (long)c->resonance_cHz);
    fprintf(f, "    .kw_ref_q24 = %ld, .f_ref_cHz = %ld, \\\n", (long)c->kw_ref_q24, (long)c->f_ref_cHz);
    fprintf(f, "    .gamma2_max_q16 = %ld, .phi_index_scale = %ld, .v_ref_um_s_q16 = %ld, \\\n",
            (long)c->gamma2_max_q16, (long)c->phi_index_scale, (long)c->v_ref_um_s_q16);
    fprintf(f, "    .phi = FEEDER_GEN_PHI_INIT");
    const codegen_bands *bd = &c->bands;
    fprintf(
        f,
        ", \\\n    .bands = {.n_steps = %lu, .f_first_cHz = %ld, .f_step_cHz = %ld, .restitution_q15 = %ld, .band = {",
        (unsigned long)bd->n_steps, (long)bd->f_first_cHz, (long)bd->f_step_cHz, (long)bd->restitution_q15);
    for (int k = 0; k < CG_BAND_STEPS; k++) {
        for (int j = 0; j < CG_BAND_SLOTS; j++) {
            const codegen_band *x = &bd->band[k][j];
            fprintf(f, "%s{%ld,%ld,%ld}",
                    j   ? ","
                    : k ? "}, {"
                        : "{",
                    (long)x->kind, (long)x->lo_g2_q16, (long)x->hi_g2_q16);
        }
    }
    fprintf(f, "}}}, \\\n    .sine = {");
    for (int i = 0; i <= CG_SINE_SIZE; i++) {
        fprintf(f, "%s%d%s", i ? "," : "", c->sine[i], (i % 16 == 15 && i < CG_SINE_SIZE) ? " \\\n      " : "");
    }
    fprintf(f, "} \\\n}\n\n#endif\n");
    return ferror(f) ? -1 : 0;
}

/* ---- the blob (firmware/app/coeff_set.h's layout) ---- */

uint32_t codegen_crc32(uint32_t crc, const void *data, size_t len)
{
    const uint8_t *p = data;
    crc = ~crc;
    for (size_t i = 0; i < len; i++) {
        crc ^= p[i];
        for (int k = 0; k < 8; k++) {
            crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
        }
    }
    return ~crc;
}

static void put_le32(uint8_t *d, uint32_t v)
{
    d[0] = (uint8_t)v;
    d[1] = (uint8_t)(v >> 8);
    d[2] = (uint8_t)(v >> 16);
    d[3] = (uint8_t)(v >> 24);
}

uint32_t codegen_blob(const codegen_coeffs *c, int have_id, uint32_t set_id, uint8_t out[CG_BLOB_BYTES])
{
    uint8_t *p = out + CG_BLOB_HEADER_BYTES;
    size_t w = 0;
#define PUT(v) put_le32(p + 4 * w++, (uint32_t)(v))
    PUT(c->n_modes);
    for (int r = 0; r < CG_MAX_MODES; r++) {
        const codegen_mode *m = &c->mode[r];
        PUT(m->a11);
        PUT(m->a12);
        PUT(m->a21);
        PUT(m->a22);
        PUT(m->b1);
        PUT(m->b2);
        PUT(m->w);
        PUT(m->kp);
        PUT(m->kq);
        PUT(m->lp);
        PUT(m->lq);
    }
    PUT(c->kd);
    PUT(c->cl_q30);
    PUT(c->resp_step_cHz);
    for (int i = 0; i < CG_RESP_SIZE; i++) {
        PUT(c->resp[i][0]);
        PUT(c->resp[i][1]);
    }
    PUT(c->sin_alpha_q30);
    PUT(c->g_lsb_a);
    PUT(c->restitution_q15);
    PUT(c->resonance_cHz);
    PUT(c->kw_ref_q24);
    PUT(c->f_ref_cHz);
    PUT(c->gamma2_max_q16);
    PUT(c->phi_index_scale);
    PUT(c->v_ref_um_s_q16);
    for (int i = 0; i < CG_PHI_SIZE; i++) {
        PUT(c->phi[i]);
    }
    PUT(c->bands.n_steps);
    PUT(c->bands.f_first_cHz);
    PUT(c->bands.f_step_cHz);
    PUT(c->bands.restitution_q15);
    for (int k = 0; k < CG_BAND_STEPS; k++) {
        for (int j = 0; j < CG_BAND_SLOTS; j++) {
            PUT(c->bands.band[k][j].kind);
            PUT(c->bands.band[k][j].lo_g2_q16);
            PUT(c->bands.band[k][j].hi_g2_q16);
        }
    }
#undef PUT
    uint32_t crc = codegen_crc32(0, p, 4 * w);
    if (!have_id) {
        set_id = crc;
    }
    put_le32(out + 0, CG_BLOB_MAGIC);
    put_le32(out + 4, CG_BLOB_VERSION);
    put_le32(out + 8, c->tick_hz);
    put_le32(out + 12, (uint32_t)(4 * w));
    put_le32(out + 16, crc);
    put_le32(out + 20, set_id);
    put_le32(out + 24, (uint32_t)c->resonance_cHz);
    put_le32(out + 28, codegen_crc32(0, out, 28));
    return set_id;
}
