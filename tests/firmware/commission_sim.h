/* commission_sim.h - commissioning in process, on host-sim in simulated
 * time, through the firmware's own command path: every step is a CAN frame
 * injected into host-sim's CAN HAL (sim_can_inject) and handled by the
 * firmware's protocol handler, every answer a frame it sent
 * (sim_can_collect). The steps are `feederctl commission`'s, without a bus:
 *
 *   1. InfoRequest (identity page): the node's tick rate;
 *   2. SweepStart (the given fields; 0 = the firmware's defaults), a
 *      HeartbeatRequest every 200 ms as feederctl sends, every SweepPoint
 *      collected until SweepResult;
 *   3. the fit: the points as `feederctl sweep --csv` writes them (the same
 *      units and roundings) into fit_beam (model/fit.h) against BASE, the
 *      call `feeder-model fit` makes;
 *   4. the set: codegen_compute + codegen_blob (model/codegen.h) with
 *      codegen's default options at the node's tick rate, the id left to
 *      the payload CRC: what `feeder-model codegen --blob` runs;
 *   5. the upload: xfer_upload (host-sim/feederctl/transfer_host.h, feederctl's host
 *      side) over TransferControl/TransferData frames to target 1;
 *   6. ConfigCommand 3 (use the stored set), acknowledged;
 *   7. InfoRequest (set pages): the stored set runs, with the blob's id,
 *      CRC and resonance.
 * Any step that fails ends it with -1 and the reason (what was done stays
 * done: a failed activation leaves the previous set running, as the
 * firmware guarantees).
 *
 * The coefficient set's fixed-point format holds a mode's w (rad/s) in
 * Q15 of an int32: up to 65535 rad/s, 10.43 kHz. The stiff plants' third
 * assumed mode (360 Hz plant 10.41 kHz, 400 Hz plant 10.72 kHz; the
 * fitted models' alike) is beyond it, and codegen refuses the set ("w =
 * ... does not fit int32"). Then, as a user would by hand, BASE's
 * `modes` is lowered by one and the sweep fitted again (the fit absorbs
 * the Ritz basis's change: 2 modes move a 360 Hz resonance by +0.12 %);
 * codegen_refused says what was refused, modes what was used. (The
 * remedy belongs in codegen or the format: a quasi-static mode at 10 kHz,
 * zeta ~3, is a compliance, not a mode to integrate at 40 kHz.)
 *
 * One difference from the command line: `feeder-model fit` writes the
 * fitted parameters to an INI file (%.10g) that codegen reads back; here
 * the fitted feeder_params go to codegen directly (the file's rounding,
 * 1e-10 relative, is below anything the set's integers resolve).
 *
 * Host-test only. Needs sim_init (host-sim/plant/sim.h) done, the accelerometer
 * on and the drive IDLE. */
#ifndef TESTS_SIM_COMMISSION_SIM_H
#define TESTS_SIM_COMMISSION_SIM_H

#include <stddef.h>
#include <stdint.h>

#include "firmware/proto/protocol.h"
#include "model/fit.h"

typedef struct {
    const char *base_params; /* BASE of the fit (the stock image's model/params/chao2007.ini) */
    unsigned node;           /* the firmware's node id (1 by default) */
    proto_sweep_start sweep; /* SweepStart's fields; all 0: the firmware's defaults */
    double sweep_limit_s;    /* simulated time allowed for the sweep (default 20 s) */
} commission_options;

typedef struct {
    uint32_t tick_hz;             /* DeviceInfo identity page */
    unsigned points;              /* SweepPoints received */
    double sweep_s;               /* SweepStart to SweepResult, simulated s */
    double measured_resonance_hz; /* SweepResult */
    fit_result fit;               /* fit_beam's (the last fit, with modes assumed modes) */
    int modes;                    /* the modes in the set (codegen leaves out those beyond its w format) */
    char codegen_refused[600];    /* codegen's refusal with more modes ("" none) */
    uint32_t set_id, set_crc;     /* the blob's header */
    double set_resonance_hz;      /* the blob's (codegen's beam_resonance_hz of the fitted feeder) */
    double upload_s;              /* Begin to the final ack, simulated s */
    uint32_t upload_bytes;
    double total_s; /* simulated s from the first frame to the last answer */
} commission_result;

void commission_default_options(commission_options *o);

/* Commissions the running host-sim node (above). Returns 0, or -1 with the
 * failed step and its reason in err; *r holds what was measured so far. */
int commission_sim(const commission_options *o, commission_result *r, char *err, size_t errlen);

/* Helpers of the same path, for the tests: one frame to the node, then
 * run (simulated) until the answer for it (CommandAck or CommandReject of
 * its cmd; for SetParam the ParamValue) arrives or 50 ms pass. Returns 0
 * acknowledged, the fw_status of a CommandReject, or -1 no answer (or a
 * ParamValue other than the value set). Other frames are dropped. */
int commission_command(unsigned node, const proto_msg *m);

/* Runs simulated ms, dropping what the firmware sends, with a
 * HeartbeatRequest to node every 200 ms (feederctl's keep-alive: the
 * command timeout stays quiet). */
void commission_run_ms(unsigned node, double ms);

#endif
