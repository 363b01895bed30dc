/* commands.c - the command table (commands.h) and the checks of a run's
 * words against its row (the help made from it: help.c). */
#include "host-sim/feederctl/commands.h"

#include <string.h>

#include "host-sim/feederctl/cmd_handlers.h"
#include "host-sim/feederctl/exit_status.h"
#include "host-sim/feederctl/request.h"

#define O(x)       OPT_BIT(OPT_##x)
#define SWEEP_OPTS (O(FROM) | O(TO) | O(STEP) | O(DWELL_MS) | O(VOLTAGE))

const char FC_KEEP_ALIVE_NOTE[] =
    "A started drive stops after cmd_timeout_ms (default 1000) without a command: keep it alive with\n"
    "'monitor --keep-alive' (HeartbeatRequests at a quarter of it), or 'set-param cmd_timeout_ms 0'.\n";

/* Each row's fields as named in fc_cmd; what a row leaves out is 0: no
 * arguments, no options, a single node, no details, nothing to check. */
static const fc_cmd TABLE[] = {
    /* ---- the drive ---- */
    {.name = "status",
     .takes = O(JSON),
     .help = "state, faults, drive, estimates, the closed loop, the track",
     .detail = "--json: one object: state, mode, faults, fault_list and flag_list (the latching faults and\n"
               "the flags by name), last_reject (null: none), voltage_v, freq_hz, amplitude_um, speed_mm_s,\n"
               "resonance_hz, saturated, ... (null where the node sends no StatusExt).\n",
     .run = status_run},
    {.name = "set",
     .needs = O(VOLTAGE) | O(FREQ),
     .takes = O(RAMP_MS),
     .flags = FC_BROADCAST,
     .help = "the open-loop drive point (SetDrive)",
     .detail = "V 0..6553.5 V, F (0, 655.35] Hz, R 0..60000 ms; the node refuses what its limits do not allow\n"
               "(out-of-range, near-resonance).\n",
     .check = drive_check_set,
     .run = drive_run_setpoint},
    {.name = "set-speed",
     .needs = O(MM_S) | O(FREQ),
     .takes = O(RAMP_MS),
     .flags = FC_BROADCAST,
     .code = PROTO_SET_SPEED,
     .help = "closed loop on the part speed (SetSpeed)",
     .detail = "S (0, 655.35] mm/s at F Hz; R ramps the frequency.\n",
     .check = drive_check_setpoint,
     .run = drive_run_setpoint},
    {.name = "set-rate",
     .needs = O(PER_MIN) | O(FREQ),
     .takes = O(RAMP_MS),
     .code = PROTO_SET_FEED_RATE,
     .help = "a feed rate in parts per minute (SetFeedRate)",
     .detail = "R (0, 600] parts/min at F Hz; R ramps the frequency. The speed loop (set-speed's) is the inner\n"
               "loop, the parts counted at the track-end gate the outer one; the pitch is rate_pitch_dmm or the\n"
               "one the gates measure (gate_dist_dmm). Refused without a gate or a pitch (wrong-state);\n"
               "'status' and FeedRateStatus say whether it is saturated.\n",
     .check = drive_check_setpoint,
     .run = drive_run_setpoint},
    {.name = "set-amplitude",
     .needs = O(UM) | O(FREQ),
     .takes = O(RAMP_MS),
     .flags = FC_BROADCAST,
     .code = PROTO_SET_AMPLITUDE,
     .help = "closed loop on the platform amplitude (SetAmplitude)",
     .detail = "A (0, 655.35] um at F Hz; R ramps the frequency.\n",
     .check = drive_check_setpoint,
     .run = drive_run_setpoint},
    {.name = "start",
     .flags = FC_BROADCAST,
     .code = PROTO_RUN_START,
     .help = "start the drive (Enable)",
     .detail = FC_KEEP_ALIVE_NOTE,
     .check = drive_check_enable,
     .run = drive_run_start},
    {.name = "stop",
     .flags = FC_BROADCAST,
     .code = PROTO_RUN_STOP,
     .help = "ramp the drive down and stop (Enable)",
     .check = drive_check_enable,
     .run = fc_run_request},
    {.name = "clear-faults",
     .flags = FC_BROADCAST,
     .code = PROTO_RUN_KEEP,
     .help = "clear the latched faults, the drive left as it is",
     .check = drive_check_enable,
     .run = fc_run_request},
    /* ---- watching ---- */
    {.name = "monitor",
     .takes = O(CSV) | O(KEEP_ALIVE),
     .help = "live values until interrupted",
     .detail = "One line per Heartbeat, or --csv: one row per Status (t_s,node,state,faults,last_reject,voltage_V,\n"
               "freq_Hz,amplitude_um,speed_mm_s). It only listens, so it does not keep a drive alive; --keep-alive\n"
               "does (a HeartbeatRequest every quarter of the node's cmd_timeout_ms, which it reads first).\n",
     .run = monitor_run},
    {.name = "scan",
     .takes = O(JSON),
     .flags = FC_BROADCAST | FC_ALL_NODES,
     .help = "the nodes that answer (Heartbeat)",
     .detail = "One line per id: state, faults and serial (the MCU's unique id, 24 hex digits); an id several\n"
               "nodes answer at (factory-fresh nodes all start at 1) is flagged 'duplicate id' with their serials:\n"
               "give each its own with set-node. --json: {nodes: [{id, serial, duplicate, state, fault_list,\n"
               "flag_list, board, version, recipe}], duplicate_ids: [...]}: one entry per serial at a duplicate id\n"
               "(its state, board, version and recipe null: the answers there can not be told apart); recipe null:\n"
               "none selected since the node started; serial null: a firmware without the serial pages.\n",
     .run = scan_run},
    {.name = "set-node",
     .needs = O(SERIAL), /* and --node N, the new id: a session option (nodes_check_set) */
     .flags = FC_ALL_NODES,
     .help = "give the node with serial S the id N, stored (NodeAssign)",
     .detail = "--node N is the new id (1..63), required; the frames go to node 0 (NodeAssign). Works while\n"
               "several nodes answer at one id: only the node whose serial matches acts. The bus is\n"
               "scanned first: a serial nobody answers with, or an id another node holds, is refused and nothing\n"
               "sent. The node stores the id (power-safe; its other stored parameters unchanged, unsaved RAM\n"
               "changes not saved) and answers from it at once; the drive must be stopped (wrong-state).\n",
     .check = nodes_check_set,
     .run = nodes_run_set},
    {.name = "diag", .takes = O(JSON), .help = "every Diag page: reset cause, tick, CAN, health", .run = diag_run},
    {.name = "info",
     .takes = O(JSON),
     .help = "firmware, board, tick rate, coefficient set, image slots",
     .detail = "--json: version, board, serial (the MCU's unique id; null: a node without the serial pages),\n"
               "tick_hz, set_source, set_id, set_crc, resonance_hz, stored_set, board_id, mode, active_slot,\n"
               "slots[{slot, version, crc, state, commit, running, writable, target}].\n",
     .run = info_run},
    /* ---- the configuration ---- */
    {.name = "get",
     .args = "PARAM",
     .nargs = 1,
     .takes = O(JSON),
     .detail = "--json: {node, index, name, value, unit, min, max}.\n",
     .help = "a parameter by name (node_id, ...) or index (GetParam)",
     .check = param_check_get,
     .run = param_run},
    {.name = "set-param",
     .args = "PARAM VALUE",
     .nargs = 2,
     .flags = FC_BROADCAST,
     .help = "set a parameter in RAM (SetParam)",
     .detail = "VALUE an integer within the parameter's limits; 'save' keeps it across resets.\n",
     .check = param_check_set,
     .run = param_run},
    {.name = "save",
     .flags = FC_BROADCAST,
     .code = PROTO_ACTION_SAVE,
     .help = "the configuration to flash",
     .check = config_check,
     .run = fc_run_request},
    {.name = "reset-defaults",
     .flags = FC_BROADCAST,
     .code = PROTO_ACTION_RESET_DEFAULTS,
     .help = "the configuration's defaults in RAM",
     .check = config_check,
     .run = fc_run_request},
    /* ---- the recipes ("feederctl recipe save ..." is recipe-save) ---- */
    {.name = "recipe-save",
     .args = "SLOT NAME",
     .nargs = 2,
     .takes = O(RAMP_MS),
     .code = PROTO_RECIPE_SAVE,
     .help = "save the set point and track timers as recipe SLOT",
     .detail = "Also written 'recipe save SLOT NAME' (and so recipe list, show, select, delete).\n"
               "SLOT 0..15, NAME 1..12 printable ASCII characters; the node's set point (SetDrive, SetSpeed or\n"
               "SetAmplitude), track_mode/track_on_ms/track_off_ms and the running coefficient set are stored in\n"
               "flash (drive stopped: a flash write needs the outputs off), power-safe; --ramp-ms R the ramp a\n"
               "select takes to it (default 0: the slew limits).\n",
     .check = recipe_check_save,
     .run = recipe_run_save},
    {.name = "recipe-list",
     .takes = O(JSON),
     .help = "every recipe slot in use",
     .detail = "--json: {node, recipes: [{slot, used, selected, name, mode, value, voltage_v | speed_mm_s |\n"
               "amplitude_um, freq_hz, ramp_ms, track_mode, track_on_ms, track_off_ms, coeffs}]} for all 16 slots.\n",
     .run = recipe_run_list},
    {.name = "recipe-show",
     .args = "SLOT",
     .nargs = 1,
     .takes = O(JSON),
     .code = PROTO_RECIPE_READ,
     .help = "one recipe slot, in full",
     .check = recipe_check_slot,
     .run = recipe_run_show},
    {.name = "recipe-select",
     .args = "SLOT",
     .nargs = 1,
     .flags = FC_BROADCAST,
     .code = PROTO_RECIPE_SELECT,
     .help = "run recipe SLOT (while running: a ramp to it)",
     .detail = "Its coefficient set (a switch only with the drive stopped), then its set point, then its track\n"
               "parameters; an empty slot, a set point outside the limits or a set switch while running are\n"
               "refused and change nothing. Selecting does not start a stopped drive ('start' does).\n",
     .check = recipe_check_slot,
     .run = recipe_run_request},
    {.name = "recipe-delete",
     .args = "SLOT",
     .nargs = 1,
     .code = PROTO_RECIPE_DELETE,
     .help = "empty recipe SLOT (drive stopped)",
     .check = recipe_check_slot,
     .run = recipe_run_request},
    {.name = "backup",
     .args = "FILE.json",
     .nargs = 1,
     .help = "configuration, recipes, stored set to a file",
     .detail = "Every parameter, the 16 recipe slots and the stored coefficient set (read back, base64), with\n"
               "the node's board and firmware version; written whole, then renamed into place.\n",
     .check = backup_check,
     .run = backup_run},
    {.name = "restore",
     .args = "FILE.json",
     .nargs = 1,
     .help = "a backup back onto the node (or a replacement), saved",
     .detail = "The whole file is checked first (JSON, format, every parameter known and in range, each recipe,\n"
               "the set's CRCs), then the node (same board, same firmware major version, the set for its tick,\n"
               "the drive stopped): a mismatch is refused and changes nothing. Then the parameters (RAM), the set,\n"
               "the recipes, one save and the set's activation; a refusal on the way puts back what the node had.\n"
               "A power cut or a lost bus mid-restore leaves the saved configuration as it was, the recipes\n"
               "written so far (each whole) and the set uploaded but not active: run restore again.\n",
     .check = restore_check,
     .run = restore_run},
    /* ---- identification and commissioning ---- */
    {.name = "sweep",
     .takes = SWEEP_OPTS | O(CSV),
     .help = "the identification sweep, each point as it arrives",
     .detail = "A stepped sine F0..F1 Hz (step S Hz, D ms settling per point, V volts in 0.5 V steps up to 127.5;\n"
               "each omitted: the firmware's default, 0.6..1.4 x its resonance, 20 V); keeps the feeder alive\n"
               "meanwhile; --csv: freq_hz,gain_m_s2_per_V,phase_deg,voltage_V on stdout (the result on stderr).\n"
               "Exit 1 if refused, aborted or no peak in range.\n",
     .check = sweep_check,
     .run = sweep_run_cmd},
    {.name = "commission",
     .needs = O(PARAMS),
     .takes = SWEEP_OPTS | O(OUT) | O(PLOT) | O(BLOB) | O(JSON),
     .help = "sweep, fit, a coefficient set for the node, activate it",
     .detail = "The sweep (options as sweep's), the beam fitted to it from --params BASE.ini (as feeder-model fit),\n"
               "the coefficient set for the node's tick rate, uploaded and activated (IDLE only), DeviceInfo read\n"
               "back; prints the measured and fitted resonance, the fitted factors, the residual (--json:\n"
               "resonance_hz, fitted_resonance_hz, leaf_spring_stiffness_factor, moment_per_volt_factor, residual,\n"
               "set_id, set_crc, ...); --out the fitted file, --plot the sweep against the fit, --blob the set.\n"
               "A sweep without a resonance in range, or one the fit refuses: exit 1, nothing uploaded.\n",
     .check = commission_check,
     .run = commission_run},
    {.name = "calibrate-speed",
     .needs = O(PARAMS) | O(MM_S),
     .takes = O(VOLTAGE) | O(FREQ) | O(RESTART) | O(OUT) | O(BLOB) | O(JSON),
     .help = "the effective tilt from a timed part speed; the set again",
     .detail = "Parts timed at S mm/s at V volts, F Hz (omitted: the running drive's point): the effective tilt\n"
               "fitted (as feeder-model fit-speed) on --params FITTED.ini (the commissioned file), the set\n"
               "regenerated, uploaded and activated. A set switches only in IDLE: with the drive running, exit 1\n"
               "and nothing changed unless --restart (stop, upload, activate, the same SetDrive / SetSpeed /\n"
               "SetAmplitude again and start).\n",
     .check = calibrate_check,
     .run = calibrate_run},
    /* ---- coefficient sets and the block transfer ---- */
    {.name = "upload-coeffs",
     .args = "FILE",
     .nargs = 1,
     .help = "a coefficient set (feeder-model codegen --blob) to the node",
     .detail = "Checked first (size, magic, version, CRCs, the node's tick rate), then stored by the block\n"
               "transfer to target 1; 'use-stored-coeffs' runs it.\n",
     .check = coeffs_check_upload,
     .run = coeffs_run_upload},
    {.name = "use-stored-coeffs",
     .code = PROTO_ACTION_USE_STORED_COEFFS,
     .help = "run the stored coefficient set (IDLE only)",
     .check = config_check,
     .run = fc_run_request},
    {.name = "use-builtin-coeffs",
     .code = PROTO_ACTION_USE_BUILTIN_COEFFS,
     .help = "run the built-in coefficient set (IDLE only)",
     .check = config_check,
     .run = fc_run_request},
    {.name = "upload",
     .args = "FILE",
     .nargs = 1,
     .needs = O(TARGET),
     .help = "a block transfer of FILE to a target, with progress",
     .detail = "FILE 1..393210 bytes; target 1 (coeffs) the coefficient set, 2 the update slot, 15 host-sim's RAM.\n",
     .check = transfer_check_upload,
     .run = transfer_run_upload},
    {.name = "transfer-status",
     .code = PROTO_XFER_QUERY,
     .help = "the block transfer's state (TransferControl Query)",
     .check = transfer_check_control,
     .run = transfer_run_control},
    {.name = "transfer-abort",
     .code = PROTO_XFER_ABORT,
     .help = "abort the block transfer (TransferControl Abort)",
     .check = transfer_check_control,
     .run = transfer_run_control},
    /* ---- the firmware update ---- */
    {.name = "flash",
     .args = "FILE.update",
     .nargs = 1,
     .takes = O(NO_RESET),
     .help = "a firmware update (build/BOARD/feeder.update)",
     .detail = "The image of the update file linked for the node's update target slot (checked first: its CRC,\n"
               "the node's board, an image for that slot), then BootCommand Reset (unless --no-reset) and the new\n"
               "image's version and slot state.\n",
     .check = flash_check,
     .run = flash_run},
    {.name = "rollback",
     .code = PROTO_BOOT_ROLLBACK,
     .help = "back to the other confirmed image (BootCommand Rollback)",
     .check = boot_check,
     .run = boot_run},
    {.name = "boot-stay",
     .code = PROTO_BOOT_STAY,
     .help = "reset into the bootloader and stay there (BootCommand Stay)",
     .check = boot_check,
     .run = boot_run},
};

#define COUNT (sizeof TABLE / sizeof TABLE[0])

unsigned fc_command_count(void)
{
    return (unsigned)COUNT;
}

const fc_cmd *fc_command_at(unsigned i)
{
    return i < COUNT ? &TABLE[i] : NULL;
}

const fc_cmd *fc_command_find(const char *name)
{
    for (unsigned i = 0; i < COUNT; i++) {
        if (strcmp(TABLE[i].name, name) == 0) {
            return &TABLE[i];
        }
    }
    return NULL;
}

int fc_run_request(session *s, fc_call *c)
{
    return req_command(s, &c->req, c->what);
}

/* ---- the words against the row ---- */

/* The options of set, in id order: "--mm-s S and --freq F". */
static void option_list(opt_set set, char *buf, size_t n)
{
    unsigned count = 0, total = 0;
    for (int id = 0; id < OPT_COUNT; id++) {
        total += (set & OPT_BIT(id)) != 0;
    }
    buf[0] = '\0';
    for (int id = 0; id < OPT_COUNT; id++) {
        if (!(set & OPT_BIT(id))) {
            continue;
        }
        char w[64];
        opt_words((opt_id)id, w, sizeof w);
        count++;
        size_t used = strlen(buf);
        snprintf(buf + used, n - used, "%s%s", count == 1 ? "" : count == total ? " and " : ", ", w);
    }
}

/* The commands that take id, quoted: "'set', 'sweep' and 'commission'". */
static void takers(opt_id id, char *buf, size_t n)
{
    unsigned count = 0, total = 0;
    for (unsigned i = 0; i < COUNT; i++) {
        total += ((TABLE[i].needs | TABLE[i].takes) & OPT_BIT(id)) != 0;
    }
    buf[0] = '\0';
    for (unsigned i = 0; i < COUNT; i++) {
        if (!((TABLE[i].needs | TABLE[i].takes) & OPT_BIT(id))) {
            continue;
        }
        count++;
        size_t used = strlen(buf);
        snprintf(buf + used, n - used, "%s'%s'", count == 1 ? "" : count == total ? " and " : ", ", TABLE[i].name);
    }
}

int fc_check_words(const fc_cmd *cmd, const opt_values *v, unsigned node)
{
    opt_set allowed = cmd->needs | cmd->takes | OPT_SESSION;
    for (int id = 0; id < OPT_COUNT; id++) {
        if (v->val[id] && !(allowed & OPT_BIT(id))) {
            char who[400];
            takers((opt_id)id, who, sizeof who);
            return usage_error("%s: %s belongs to %s", cmd->name, opt_info_of((opt_id)id)->name, who);
        }
    }
    unsigned nargs = (unsigned)v->npos - 1;
    if (nargs < cmd->nargs) {
        return usage_error("%s: needs %s", cmd->name, cmd->args);
    }
    if (nargs > cmd->nargs) {
        return usage_error("%s: unexpected argument '%s'", cmd->name, v->pos[cmd->nargs + 1]);
    }
    opt_set missing = 0;
    for (int id = 0; id < OPT_COUNT; id++) {
        if ((cmd->needs & OPT_BIT(id)) && !v->val[id]) {
            missing |= OPT_BIT(id);
        }
    }
    if (missing) {
        char list[200];
        option_list(cmd->needs, list, sizeof list);
        return usage_error("%s: needs %s", cmd->name, list);
    }
    if (node == PROTO_NODE_BROADCAST && !(cmd->flags & FC_BROADCAST)) {
        return usage_error("%s: needs one node (--node 1..63)", cmd->name);
    }
    return 0;
}
