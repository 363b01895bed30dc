/* can_run.c - see can_run.h: one feeder's real-time run, or the --nodes
 * children's. */
#include "host-sim/can_run.h"

#include <stdio.h>
#include <stdlib.h>
#include <unistd.h>

#include "firmware/store/config.h"
#include "firmware/store/config_store.h"
#include "firmware/app/protocol.h"
#include "firmware/proto/transfer.h"
#include "model/cli/args.h"
#include "host-sim/can_bridge.h"
#include "host-sim/hal/sim_hw.h"
#include "host-sim/nodes.h"
#include "host-sim/run_report.h"
#include "host-sim/scratch_sink.h"

/* --node: one id (every feeder), or with --nodes N a list of N ("1,1,2");
 * without it 1, or 1..N with --nodes. */
static int parse_node_ids(const char *arg, unsigned n, unsigned *ids, char *err, size_t errlen)
{
    for (unsigned i = 0; i < n; i++) {
        ids[i] = arg ? 0u : (n > 1 ? i + 1u : 1u);
    }
    if (!arg) {
        return 0;
    }
    unsigned k = 0;
    for (const char *p = arg;; k++) {
        char *end;
        long v = strtol(p, &end, 10);
        if (end == p || v < 1 || v > 63 || (*end != ',' && *end != '\0') || k >= n) {
            snprintf(err, errlen, "--node: expected one node id 1..63%s, got '%s'",
                     n > 1 ? " or a list of one per feeder (--nodes)" : "", arg);
            return -1;
        }
        ids[k] = (unsigned)v;
        if (*end == '\0') {
            break;
        }
        p = end + 1;
    }
    if (k == 0) {
        for (unsigned i = 1; i < n; i++) {
            ids[i] = ids[0]; /* one id for all: factory-fresh feeders */
        }
    } else if (k + 1 != n) {
        snprintf(err, errlen, "--node: %u ids for %u feeders", k + 1, n);
        return -1;
    }
    return 0;
}

/* One feeder's real-time run (the process's, or a --nodes child's). With
 * --json, stdout carries the JSON object alone: whatever the run prints
 * (the bridge's banner and summary, slcan-pty's path line) goes to
 * stderr. node 0: the configuration's. Returns the exit status. */
static int can_run(const can_run_args *a, unsigned instance, unsigned node, const char *spec)
{
    char err[512];
    a->o->instance = instance;
    if (sim_init(a->o, err, sizeof err)) {
        return host_sim_fail(err);
    }
    if (node) {
        /* as a board whose stored configuration has this node id */
        cfg_set(CFG_NODE_ID, (int32_t)node);
        protocol_init();
    }
    transfer_register(TRANSFER_TARGET_SCRATCH, scratch_sink());
    FILE *log = NULL;
    if (a->log_path && !(log = fopen(a->log_path, "w"))) {
        return host_sim_fail("--can-log: cannot write the file");
    }
    if (log) {
        /* line by line: a script follows the feeder's clock in it */
        setvbuf(log, NULL, _IOLBF, 0);
    }
    int saved = -1;
    if (a->json) {
        fflush(stdout);
        saved = dup(STDOUT_FILENO);
        if (saved < 0 || dup2(STDERR_FILENO, STDOUT_FILENO) < 0) {
            if (log) {
                fclose(log);
            }
            return host_sim_fail("--json: cannot set stdout aside");
        }
    }
    int br = can_bridge_run(spec, a->seconds, stdout, log, a->port_file, err, sizeof err);
    if (a->json) {
        fflush(stdout);
        dup2(saved, STDOUT_FILENO);
        close(saved);
    }
    if (log) {
        fclose(log);
    }
    if (br) {
        char msg[600];
        snprintf(msg, sizeof msg, "--can %s: %s", spec, err);
        return host_sim_fail(msg);
    }
    if (a->json) {
        /* the same object as without --can, at the end of the
         * real-time run (--seconds, SIGTERM or SIGINT) */
        run_report_json(-1, -1, 0);
        return 0;
    }
    run_report_state();
    uint32_t slen;
    const uint8_t *sc = scratch_content(&slen);
    printf("scratch target: %u bytes, CRC-32 0x%08x, %u commits, %u aborts\n", (unsigned)slen,
           (unsigned)(sc ? cfg_store_crc32(0, sc, slen) : 0), (unsigned)scratch_commits(), (unsigned)scratch_aborts());
    if (a->scratch_out) {
        FILE *so = fopen(a->scratch_out, "wb");
        if (!so || (slen && fwrite(sc, 1, slen, so) != slen) || fclose(so) != 0) {
            return host_sim_fail("--scratch-out: cannot write the file");
        }
    }
    return 0;
}

static int node_child(void *ctx, unsigned instance, unsigned node_id, const char *spec)
{
    return can_run(ctx, instance, node_id, spec);
}

int can_run_main(can_run_args *a, const char *spec, const char *nodes_opt, const char *node_opt)
{
    char err[512];
    unsigned ids[NODES_MAX];
    long nn = 1;
    if (nodes_opt && args_int("nodes", nodes_opt, 1, NODES_MAX, &nn, err, sizeof err)) {
        return host_sim_fail(err);
    }
    if (parse_node_ids(node_opt, (unsigned)nn, ids, err, sizeof err)) {
        return host_sim_fail(err);
    }
    if (!nodes_opt) {
        return can_run(a, 0, node_opt ? ids[0] : 0, spec);
    }
    if (a->log_path || a->scratch_out || a->port_file) {
        return host_sim_fail(a->log_path      ? "--can-log takes one feeder: not with --nodes"
                             : a->scratch_out ? "--scratch-out takes one feeder: not with --nodes"
                                              : "--port-file takes one feeder: not with --nodes");
    }
    /* the bus's bit rate: the firmware's, as a feeder starts it */
    if (sim_init(a->o, err, sizeof err)) {
        return host_sim_fail(err);
    }
    int r = nodes_run(spec, (unsigned)nn, ids, g_hw.can_bitrate, a->json, a->json ? stderr : stdout, node_child, a, err,
                      sizeof err);
    if (r < 0) {
        char msg[600];
        snprintf(msg, sizeof msg, "--can %s: %s", spec, err);
        return host_sim_fail(msg);
    }
    return r;
}
