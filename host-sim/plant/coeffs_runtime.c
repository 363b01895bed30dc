/* coeffs_runtime.c - see coeffs_runtime.h. */
#include "host-sim/plant/coeffs_runtime.h"

#include <string.h>

#include "feeder_coeffs.h" /* the build's own set (build/host/gen): its speed table */

_Static_assert((int)CG_MAX_MODES == (int)FW_MAX_MODES && (int)CG_SINE_SIZE == (int)FW_SINE_SIZE &&
                   (int)CG_PHI_SIZE == (int)FW_PHI_SIZE && (int)CG_RESP_SIZE == (int)FW_RESP_SIZE &&
                   (int)CG_LOCKIN_AVG == (int)FW_LOCKIN_AVG && (int)CG_W_SHIFT == (int)FW_W_SHIFT &&
                   (int)CG_K_SHIFT == (int)FW_K_SHIFT && (int)CG_KD_SHIFT == (int)FW_KD_SHIFT &&
                   (int)CG_U_SHIFT == (int)FW_U_SHIFT && (int)CG_L_SHIFT == (int)FW_L_SHIFT,
               "model/codegen.h and firmware/tick/coeffs.h disagree on sizes");

void coeffs_convert(const codegen_coeffs *in, fw_coeffs *out)
{
    memset(out, 0, sizeof *out);
    out->tick_hz = in->tick_hz;
    out->n_modes = in->n_modes;
    for (unsigned r = 0; r < FW_MAX_MODES; r++) {
        const codegen_mode *m = &in->mode[r];
        out->mode[r] = (fw_mode_coeffs){m->a11, m->a12, m->a21, m->a22, m->b1, m->b2, m->w, m->kp, m->kq, m->lp, m->lq};
    }
    out->kd = in->kd;
    out->cl_q30 = in->cl_q30;
    memcpy(out->resp, in->resp, sizeof out->resp);
    out->resp_step_cHz = in->resp_step_cHz;
    out->sin_alpha_q30 = in->sin_alpha_q30;
    out->g_lsb_a = in->g_lsb_a;
    out->restitution_q15 = in->restitution_q15;
    out->resonance_cHz = in->resonance_cHz;
    out->kw_ref_q24 = in->kw_ref_q24;
    out->f_ref_cHz = in->f_ref_cHz;
    out->gamma2_max_q16 = in->gamma2_max_q16;
    out->phi_index_scale = in->phi_index_scale;
    out->v_ref_um_s_q16 = in->v_ref_um_s_q16;
    memcpy(out->phi, in->phi, sizeof out->phi);
    _Static_assert(sizeof out->bands == sizeof in->bands, "the bands mirror each other");
    memcpy(&out->bands, &in->bands, sizeof out->bands);
    memcpy(out->sine, in->sine, sizeof out->sine);
}

int coeffs_for(const feeder_params *p, uint32_t tick_hz, fw_coeffs *out, char *err, size_t errlen)
{
    /* The last set, kept: tests start many simulations on one parameter
     * set, and the speed table takes a few hundred milliseconds. */
    static codegen_coeffs c;
    static feeder_params last_p;
    static uint32_t last_tick;
    static int have;
    if (!have || last_tick != tick_hz || memcmp(&last_p, p, sizeof *p) != 0) {
        if (!have) {
            /* the built-in set's speed table (~0.3 s to compute), computed
             * by the same code when this program was built: codegen hands
             * it out for a part with the same restitution and table extent
             * (most runs), bit for bit what it would compute */
            static const uint32_t builtin_phi[CG_PHI_SIZE] = FEEDER_GEN_PHI_INIT;
            codegen_phi_known(FEEDER_GEN_PHI_G2MAX, FEEDER_GEN_PHI_E, builtin_phi);
        }
        codegen_options o;
        codegen_default_options(&o);
        o.tick_hz = tick_hz;
        have = 0;
        if (codegen_compute(p, &o, &c, NULL, err, errlen)) {
            return -1;
        }
        last_p = *p;
        last_tick = tick_hz;
        have = 1;
    }
    coeffs_convert(&c, out);
    return 0;
}

int coeffs_for_bands(const feeder_params *p, uint32_t tick_hz, const bands_options *bo, fw_coeffs *out, char *err,
                     size_t errlen)
{
    if (coeffs_for(p, tick_hz, out, err, errlen)) {
        return -1;
    }
    if (!bo) {
        return 0;
    }
    static codegen_coeffs c; /* only gamma2_max and f_ref are read, and the bands written */
    static feeder_params last_p;
    static bands_options last_o;
    static int have;
    if (!have || memcmp(&last_p, p, sizeof *p) != 0 || memcmp(&last_o, bo, sizeof *bo) != 0) {
        have = 0;
        memset(&c, 0, sizeof c);
        c.gamma2_max_q16 = out->gamma2_max_q16;
        c.f_ref_cHz = out->f_ref_cHz;
        if (codegen_add_bands(p, bo, &c, err, errlen)) {
            return -1;
        }
        last_p = *p;
        last_o = *bo;
        have = 1;
    }
    memcpy(&out->bands, &c.bands, sizeof out->bands);
    return 0;
}
