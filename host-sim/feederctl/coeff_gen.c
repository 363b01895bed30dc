/* coeff_gen.c - see coeff_gen.h. */
#include "host-sim/feederctl/coeff_gen.h"

#include <stdio.h>

#include "firmware/store/coeff_blob.h"
#include "firmware/proto/transfer.h"
#include "firmware/store/config_params.h"
#include "model/beam.h"
#include "feeder_coeffs.h" /* the build's own set (build/host/gen): its speed table */
#include "host-sim/feederctl/exit_status.h"
#include "host-sim/feederctl/files.h"
#include "host-sim/feederctl/names.h"
#include "host-sim/feederctl/request.h"
#include "host-sim/feederctl/upload.h"

/* the model writes the layout the firmware reads (coeff_blob.h) */
_Static_assert((int)CG_BLOB_BYTES == (int)COEFF_SET_BYTES,
               "blob size: model/codegen.h against firmware/store/coeff_blob.h");
_Static_assert((int)CG_BLOB_VERSION == (int)COEFF_SET_VERSION, "blob version");

enum { H_PAYLOAD_CRC = 16 }; /* the header's payload CRC word (coeff_blob.h) */

int gen_load_params(const char *cmd, const char *path, feeder_params *p)
{
    char err[600];
    if (feeder_params_load(path, p, err, sizeof err)) {
        return usage_error("%s: --params: %s", cmd, err);
    }
    beam_model b;
    if (beam_build(p, 0, &b)) {
        return usage_error("%s: --params %s: the beam's eigenproblem has no positive solution", cmd, path);
    }
    return 0;
}

int gen_node_info(session *s, node_info *ni)
{
    proto_info p[PROTO_INFO_PAGES];
    int rc = req_info(s, p);
    if (rc) {
        return rc;
    }
    ni->tick_hz = p[PROTO_INFO_IDENTITY].p.identity.tick_hz;
    ni->stored = (p[PROTO_INFO_SET].p.set.flags & PROTO_SET_STORED) != 0;
    ni->set_id = p[PROTO_INFO_SET].p.set.set_id;
    ni->set_crc = p[PROTO_INFO_SET_CRC].p.set_crc.crc;
    ni->set_resonance_hz = p[PROTO_INFO_SET_CRC].p.set_crc.resonance_cHz / 100.0;
    return 0;
}

int gen_set_for(session *s, const feeder_params *p, uint32_t tick_hz, gen_set *g)
{
    static codegen_coeffs c;
    codegen_options o;
    codegen_report rep;
    char err[512];
    int32_t fmin = 0, fmax = 0;
    int rc;
    if ((rc = req_get_param(s, CFG_FMIN_CHZ, &fmin)) || (rc = req_get_param(s, CFG_FMAX_CHZ, &fmax))) {
        return fc_fail(rc, "node %u: the working range (fmin_cHz, fmax_cHz) not read; nothing uploaded", s->node);
    }
    codegen_default_options(&o);
    o.tick_hz = tick_hz;
    bands_options bo;
    bands_default_options(&bo);
    bo.f_lo_hz = fmin / 100.0;
    bo.f_hi_hz = fmax / 100.0;
    bo.n_steps = fmax > fmin ? 2 : 1;
    static int seeded;
    if (!seeded) {
        /* the built-in set's speed table, computed by the same code when
         * feederctl was built: codegen hands it out for a part with the
         * same restitution and table extent, bit for bit (~0.3 s a set) */
        static const uint32_t builtin_phi[CG_PHI_SIZE] = FEEDER_GEN_PHI_INIT;
        codegen_phi_known(FEEDER_GEN_PHI_G2MAX, FEEDER_GEN_PHI_E, builtin_phi);
        seeded = 1;
    }
    if (codegen_compute(p, &o, &c, &rep, err, sizeof err) || codegen_add_bands(p, &bo, &c, err, sizeof err)) {
        return fc_fail(EXIT_REJECTED, "no coefficient set for a %lu Hz tick: %s; nothing uploaded",
                       (unsigned long)tick_hz, err);
    }
    g->id = codegen_blob(&c, 0, 0, g->blob);
    g->crc = files_le32(g->blob + H_PAYLOAD_CRC);
    g->resonance_hz = rep.resonance_hz;
    return 0;
}

int gen_upload_activate(session *s, const gen_set *g, node_info *after, double *upload_s)
{
    double t0 = session_now_s();
    int rc = upload_run(s, g->blob, CG_BLOB_BYTES, TRANSFER_TARGET_COEFFS, true);
    *upload_s = session_now_s() - t0;
    if (rc) {
        return rc;
    }
    proto_msg use = {.cmd = PROTO_CONFIG_COMMAND, .node = (uint8_t)s->node};
    use.u.action = PROTO_ACTION_USE_STORED_COEFFS;
    unsigned reason = 0;
    rc = req_command_quiet(s, &use, &reason);
    if (rc == EXIT_REJECTED) {
        return fc_fail(rc, "node %u: the set 0x%08lX is stored, but use-stored-coeffs was rejected: %s", s->node,
                       (unsigned long)g->id, name_reject(reason));
    }
    if (rc || (rc = gen_node_info(s, after))) {
        return rc;
    }
    if (!after->stored || after->set_id != g->id || after->set_crc != g->crc) {
        return fc_fail(EXIT_REJECTED,
                       "node %u runs the %s set 0x%08lX (CRC 0x%08lX), not the uploaded 0x%08lX (CRC "
                       "0x%08lX)",
                       s->node, after->stored ? "stored" : "built-in", (unsigned long)after->set_id,
                       (unsigned long)after->set_crc, (unsigned long)g->id, (unsigned long)g->crc);
    }
    return 0;
}

typedef struct {
    const feeder_params *p;
    const char *header;
} params_file;

static int write_params(FILE *f, const void *ctx)
{
    const params_file *pf = ctx;
    return feeder_params_write(f, pf->p, pf->header);
}

int gen_write_params(const char *path, const feeder_params *p, const char *header)
{
    params_file pf = {p, header};
    return files_write(path, write_params, &pf);
}
