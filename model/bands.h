/* bands.h - the multi-motion bands a coefficient set carries
 * (firmware/tick/coeffs.h fw_bands): per frequency step, the Gamma^2
 * ranges where a bounce that never rests coexists with the motion from
 * rest (CG_BAND_BOUNCE) and where the motion from rest itself rests only
 * every few cycles or more (CG_BAND_LONG, from its first period doubling),
 * found by follow_motions (model/follow.h, what `feeder-model speed`
 * lists) on a grid of throw numbers.
 *
 * Each band is widened to the neighbouring grid points that showed one
 * motion (so every grid point with more than one lies inside a band), and
 * one still open at the grid's top runs to gamma2_max. More runs than
 * CG_BAND_SLOTS: the nearest runs of the same kind are merged (a band
 * then also covers the gap between them: on the safe side).
 *
 * Host-only code. */
#ifndef FEEDER_BANDS_H
#define FEEDER_BANDS_H

#include <stddef.h>
#include <stdint.h>

#include "model/params.h"

enum { CG_BAND_STEPS = 4, CG_BAND_SLOTS = 4, CG_BAND_NONE = 0, CG_BAND_BOUNCE = 1, CG_BAND_LONG = 2 };

typedef struct {
    int32_t kind, lo_g2_q16, hi_g2_q16;
} codegen_band;

typedef struct {
    uint32_t n_steps;
    int32_t f_first_cHz, f_step_cHz, restitution_q15;
    codegen_band band[CG_BAND_STEPS][CG_BAND_SLOTS];
} codegen_bands;

typedef struct {
    double f_lo_hz, f_hi_hz; /* the working range: steps at both ends and between */
    int n_steps;             /* 1..CG_BAND_STEPS (1: at f_lo only) */
    double gamma_hi;         /* the grid's top (beyond it, a band open there runs on) */
    double d_gamma;          /* the grid's step */
    int budget_cycles;       /* follow_motions' budget per point */
} bands_options;

/* f_lo_hz = f_hi_hz = 250, 1 step, Gamma up to 2.5 in steps of 0.01,
 * 1000 cycles. */
void bands_default_options(bands_options *o);

/* The bands of p's part (restitution p->restitution) into *out, for a set
 * whose speed table reaches gamma2_max_q16 and whose f_ref is f_ref_hz.
 * 0, or -1 with the reason in err. */
int bands_compute(const feeder_params *p, const bands_options *o, int32_t gamma2_max_q16, double f_ref_hz,
                  codegen_bands *out, char *err, size_t errlen);

#endif
