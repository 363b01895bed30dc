/* coeff_gen.h - what commission and calibrate-speed share: the parameter
 * file loaded, a coefficient set generated in process for the node's tick
 * (model/codegen.h, as `feeder-model codegen --blob`), uploaded, activated
 * and read back, a parameter file written. Host only. */
#ifndef FEEDERCTL_COEFF_GEN_H
#define FEEDERCTL_COEFF_GEN_H

#include <stdbool.h>
#include <stdint.h>

#include "model/codegen.h"
#include "model/params.h"
#include "host-sim/feederctl/session.h"

/* What DeviceInfo says of the node's tick and running set. */
typedef struct {
    uint32_t tick_hz;
    bool stored; /* the running set is the stored one */
    uint32_t set_id, set_crc;
    double set_resonance_hz;
} node_info;

typedef struct {
    uint8_t blob[CG_BLOB_BYTES];
    uint32_t id, crc;
    double resonance_hz; /* the model's, as codegen reports it */
} gen_set;

/* The parameter file (--params) into *p, its beam solvable. 0, or
 * EXIT_USAGE ("CMD: --params: ..."). */
int gen_load_params(const char *cmd, const char *path, feeder_params *p);

/* DeviceInfo's pages into *ni. 0 or the exit status (printed). */
int gen_node_info(session *s, node_info *ni);

/* The set of p for tick_hz into *g, with the multi-motion bands of p's
 * part over the node's working range (fmin_cHz..fmax_cHz, read from s:
 * a step at each end; model/bands.h). 0, or EXIT_REJECTED with the reason
 * ("no coefficient set for a N Hz tick: ...; nothing uploaded"), or the
 * parameter read's status. */
int gen_set_for(session *s, const feeder_params *p, uint32_t tick_hz, gen_set *g);

/* The upload (target 1, quiet), ConfigCommand use-stored (IDLE only),
 * DeviceInfo read back: the running set must be the stored one with g's
 * id and CRC. *after: the node then; *upload_s the transfer's time. 0 or
 * the exit status (printed). */
int gen_upload_activate(session *s, const gen_set *g, node_info *after, double *upload_s);

/* p written to path as a parameter file with header, atomically (files.h). */
int gen_write_params(const char *path, const feeder_params *p, const char *header);

#endif
