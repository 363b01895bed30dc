/* cmd_coeffs.c - upload-coeffs FILE: a coefficient set that `feeder-model
 * codegen --blob` wrote, checked as far as the host can and against the
 * node's tick rate, then the block transfer to target 1, whose sink
 * verifies it whole before it is stored. (use-stored-coeffs and
 * use-builtin-coeffs are ConfigCommands: cmd_param.c.) */
#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "firmware/store/coeff_blob.h"
#include "firmware/base/crc32.h"
#include "firmware/proto/transfer.h"
#include "host-sim/feederctl/cmd_handlers.h"
#include "host-sim/feederctl/exit_status.h"
#include "host-sim/feederctl/files.h"
#include "host-sim/feederctl/request.h"
#include "host-sim/feederctl/upload.h"
#include "host-sim/feederctl/wire_names.h"

/* the header's words (coeff_blob.h) */
enum { H_VERSION = 4, H_TICK_HZ = 8, H_PAYLOAD_LEN = 12, H_PAYLOAD_CRC = 16, H_SET_ID = 20, H_HEADER_CRC = 28 };

static uint8_t blob[COEFF_SET_BYTES + 1];

const char *coeffs_blob_problem(const uint8_t *b, size_t n)
{
    if (n != COEFF_SET_BYTES) {
        return n > COEFF_SET_BYTES ? "not a coefficient set: longer than a set"
                                   : "not a coefficient set: shorter than a set";
    }
    if (files_le32(b) != COEFF_SET_MAGIC) {
        return "not a coefficient set (magic)";
    }
    if (files_le32(b + H_VERSION) != COEFF_SET_VERSION) {
        return "a coefficient set of another format version";
    }
    const uint32_t payload = COEFF_SET_BYTES - COEFF_SET_HEADER_BYTES;
    if (crc32_update(0, b, H_HEADER_CRC) != files_le32(b + H_HEADER_CRC) || files_le32(b + H_PAYLOAD_LEN) != payload ||
        crc32_update(0, b + COEFF_SET_HEADER_BYTES, payload) != files_le32(b + H_PAYLOAD_CRC)) {
        return "a damaged coefficient set (CRC or length)";
    }
    return NULL;
}

/* The set in path, checked as far as the host can (size, magic, version,
 * CRCs; the node checks every bound again before it stores it). */
static int load_blob(const char *path)
{
    size_t n;
    if (files_read(path, blob, sizeof blob, &n)) {
        return usage_error("upload-coeffs: cannot read '%s': %s", path, strerror(errno));
    }
    if (n == COEFF_SET_BYTES && files_le32(blob) == COEFF_SET_MAGIC &&
        files_le32(blob + H_VERSION) != COEFF_SET_VERSION) {
        return usage_error("upload-coeffs: '%s': format version %lu, this feederctl knows %d", path,
                           (unsigned long)files_le32(blob + H_VERSION), COEFF_SET_VERSION);
    }
    const char *why = coeffs_blob_problem(blob, n);
    if (why) {
        return usage_error("upload-coeffs: '%s' is %s (%d bytes)", path, why, COEFF_SET_BYTES);
    }
    return 0;
}

int coeffs_check_upload(fc_call *c)
{
    return load_blob(c->opt->pos[1]);
}

int coeffs_run_upload(session *s, fc_call *c)
{
    (void)c;
    proto_info p[PROTO_INFO_PAGES];
    int rc = req_info(s, p);
    if (rc) {
        return rc;
    }
    uint32_t node_tick = p[PROTO_INFO_IDENTITY].p.identity.tick_hz, set_tick = files_le32(blob + H_TICK_HZ);
    if (node_tick != set_tick) {
        printf("node %u: upload-coeffs: rejected: the set is for a %lu Hz tick, the node runs at %lu Hz "
               "(feeder-model codegen --tick-hz %lu)\n",
               s->node, (unsigned long)set_tick, (unsigned long)node_tick, (unsigned long)node_tick);
        return EXIT_REJECTED;
    }
    if ((rc = upload_run(s, blob, COEFF_SET_BYTES, TRANSFER_TARGET_COEFFS, false)) || (rc = req_info(s, p))) {
        return rc;
    }
    printf("node %u: upload-coeffs: set 0x%08lX stored (%s); run it with use-stored-coeffs\n", s->node,
           (unsigned long)files_le32(blob + H_SET_ID), wire_stored_state(p[PROTO_INFO_SET].p.set.stored_state));
    return 0;
}
