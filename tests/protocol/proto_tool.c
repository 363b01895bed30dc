/* proto-tool: the firmware's codec (firmware/app/protocol.c) as a line-based
 * filter, so a Python test can compare it with the DBC through canmatrix
 * (tests/protocol/test_dbc.py).
 *
 * Reads commands from stdin, one per line, answers each with one line:
 *   list                        "msg NAME CMD DLC SIG..." per message, then
 *                               "param INDEX NAME" per configuration
 *                               parameter (cfg_describe), "state I NAME"
 *                               and "reason I NAME" (host-sim/feederctl/names.c),
 *                               then "end"
 *   encode NODE NAME SIG=RAW... "ok ID HEX" (the frame), or "error ..."
 *   decode ID HEX               "ok NODE NAME SIG=RAW ..." (every signal,
 *                               raw integer values), or "reject REASON"
 * Signal names are the DBC's; values are raw (unscaled) integers. A
 * multiplexed message (Diag, TransferControl, DeviceInfo) lists every signal;
 * decode prints its multiplexor (Page, Op) and that value's signals only, in
 * the listed order. */
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "firmware/store/config.h"
#include "firmware/proto/protocol.h"
#include "host-sim/feederctl/names.h"

/* B48: 6 bytes, little-endian; L3: bits 0-2; NIB: the 4 bits from bit */
/* LE16: 2 bytes little-endian at any offset */
typedef enum { U8, U16, S16, I32, U32, BIT, S8, B48, L3, NIB, LE16 } ftype;

enum { MAX_FIELDS = 112, ANY_PAGE = -1 };

typedef struct {
    const char *name;
    size_t offset; /* in proto_msg */
    ftype type;
    int page;     /* Diag: the page the signal belongs to (ANY_PAGE: all; 0 is page 0 only in Diag) */
    unsigned bit; /* BIT: the bit of the byte at offset */
} field;

typedef struct {
    unsigned cmd;
    field f[MAX_FIELDS];
} layout;

/* the field initialisers, one macro a line (a table, kept as written) */
/* clang-format off */
#define F(n, member, t) {n, offsetof(proto_msg, u.member), t, ANY_PAGE, 0}
#define D(n, member, t, pg) {n, offsetof(proto_msg, u.diag.p.member), t, pg, 0}
#define X(n, member, t) {n, offsetof(proto_msg, u.member), t, PROTO_XFER_BEGIN, 0}
#define DB(n, bitv) {n, offsetof(proto_msg, u.diag.p.run.health), BIT, PROTO_DIAG_RUN, bitv}
#define FB(n, member, bitv) {n, offsetof(proto_msg, u.member), BIT, ANY_PAGE, bitv}
/* DeviceInfo (multiplexed by Page as Diag is) */
#define IN(n, member, t, pg) {n, offsetof(proto_msg, u.info.p.member), t, pg, 0}
#define IC(n, i, pg) {n, offsetof(proto_msg, u.info.p.text) + (i), U8, pg, 0}
#define IB(n, bitv) {n, offsetof(proto_msg, u.info.p.set.flags), BIT, PROTO_INFO_SET, bitv}
/* the image slots' pages */
#define SL(n, t, pg, bitv) {n, offsetof(proto_msg, u.info.p.slot.flags), t, pg, bitv}
#define SLOT_FIELDS(X, pg)                                                                                  \
    SL("Slot" X "State", L3, pg, 0), SL("Slot" X "Running", BIT, pg, 3), SL("Slot" X "Writable", BIT, pg, 4), \
        SL("Slot" X "UpdateTarget", BIT, pg, 5), IN("Slot" X "BodyCrc", slot.body_crc, U32, pg),            \
        IN("Slot" X "Commit", slot.commit, U16, pg)
#define TEXT14(pfx, pga, pgb)                                                                               \
    IC(pfx "0", 0, pga), IC(pfx "1", 1, pga), IC(pfx "2", 2, pga), IC(pfx "3", 3, pga), IC(pfx "4", 4, pga),  \
        IC(pfx "5", 5, pga), IC(pfx "6", 6, pga), IC(pfx "7", 0, pgb), IC(pfx "8", 1, pgb), IC(pfx "9", 2, pgb), \
        IC(pfx "10", 3, pgb), IC(pfx "11", 4, pgb), IC(pfx "12", 5, pgb), IC(pfx "13", 6, pgb)
#define TEXT7(pfx, a, pg) IC(pfx #a "0", 0, pg), IC(pfx #a "1", 1, pg), IC(pfx #a "2", 2, pg), IC(pfx #a "3", 3, pg), \
                          IC(pfx #a "4", 4, pg), IC(pfx #a "5", 5, pg), IC(pfx #a "6", 6, pg)
/* the recipes: multiplexed by Op (RecipeCommand) or Page (RecipeInfo) */
#define RN(n, member, t, pg) {n, offsetof(proto_msg, u.recipe.member), t, pg, 0}
#define RC(n, i, pg) {n, offsetof(proto_msg, u.recipe.name) + (i), U8, pg, 0}
#define RNAME RC("NameChar0", 0, 1), RC("NameChar1", 1, 1), RC("NameChar2", 2, 1), RC("NameChar3", 3, 1), \
              RC("NameChar4", 4, 1), RC("NameChar5", 5, 1), RC("NameChar6", 6, 1), RC("NameChar7", 0, 2),   \
              RC("NameChar8", 1, 2), RC("NameChar9", 2, 2), RC("NameChar10", 3, 2), RC("NameChar11", 4, 2)
#define RPAGES RN("Mode", mode, U8, 3), RN("Value", value, U16, 3), RN("Frequency_Hz", freq_cHz, U16, 3),       \
               RN("RampTime_ms", ramp_ms, U16, 3), RN("TrackMode", mode, U8, 4), RN("TrackOn_ms", on_ms, U16, 4), \
               RN("TrackOff_ms", off_ms, U16, 4), RN("Coeffs", coeffs, U8, 4)
#define NA(n, i, op) {n, offsetof(proto_msg, u.node_assign.serial) + (i), U8, op, 0}
/* clang-format on */

static const layout LAYOUTS[] = {
    {PROTO_ENABLE, {F("Run", enable.run, U8), F("ClearFaults", enable.clear_faults, U8)}},
    {PROTO_SET_DRIVE,
     {F("Voltage_V", set_drive.voltage_dV, U16), F("Frequency_Hz", set_drive.freq_cHz, U16),
      F("RampTime_ms", set_drive.ramp_ms, U16)}},
    {PROTO_HEARTBEAT_REQUEST, {F("ReplyHeartbeat", hb_request.heartbeat, U8), F("ReplyStatus", hb_request.status, U8)}},
    {PROTO_GET_PARAM, {F("Index", param.index, U8)}},
    {PROTO_SET_PARAM, {F("Index", param.index, U8), F("Value", param.value, I32)}},
    {PROTO_CONFIG_COMMAND, {F("Action", action, U8)}},
    {PROTO_HEARTBEAT,
     {F("State", heartbeat.state, U8), F("Faults", heartbeat.faults, U16), F("LastReject", heartbeat.last_reject, U8),
      F("Counter", heartbeat.counter, U8), F("TrackFull", heartbeat.track_full, U8)}},
    {PROTO_COMMAND_REJECT, {F("Command", answer.command, U8), F("Reason", answer.reason, U8)}},
    {PROTO_COMMAND_ACK, {F("Command", answer.command, U8)}},
    {PROTO_STATUS,
     {F("Voltage_V", status.voltage_dV, U16), F("Frequency_Hz", status.freq_cHz, U16),
      F("EstAmplitude_um", status.amplitude_cum, U16), F("EstSpeed_mm_s", status.speed_cmm_s, S16)}},
    {PROTO_PARAM_VALUE, {F("Index", param.index, U8), F("Value", param.value, I32)}},
    {PROTO_DIAG_REQUEST, {F("Page", diag_page, U8)}},
    /* the identification sweep */
    {PROTO_SWEEP_START,
     {F("F0_Hz", sweep_start.f0_cHz, U16), F("F1_Hz", sweep_start.f1_cHz, U16), F("Step_Hz", sweep_start.step_cHz, U16),
      F("Dwell_ms", sweep_start.dwell_4ms, U8), F("Voltage_V", sweep_start.voltage_500mV, U8)}},
    {PROTO_SWEEP_POINT,
     {F("Frequency_Hz", sweep_point.freq_cHz, U16), F("Gain_m_s2_per_V", sweep_point.gain_10u, U32),
      F("Phase_deg", sweep_point.phase_cdeg, S16), F("Voltage_V", sweep_point.voltage_500mV, U8)}},
    {PROTO_SWEEP_RESULT,
     {F("Status", sweep_result.status, U8), F("AbortReason", sweep_result.reason, U8),
      F("Resonance_Hz", sweep_result.resonance_cHz, U16), F("PeakGain_m_s2_per_V", sweep_result.peak_gain_mg, U16),
      F("Points", sweep_result.points, U8), F("CrossOffset_Hz", sweep_result.cross_offset_dHz, S8)}},
    {PROTO_DIAG,
     {F("Page", diag.page, U8),
      D("ResetCause", reset.cause, U8, PROTO_DIAG_RESET),
      D("FaultException", reset.exception, U8, PROTO_DIAG_RESET),
      D("FaultPC", reset.pc, U32, PROTO_DIAG_RESET),
      D("TickOverruns", timing.overruns, U32, PROTO_DIAG_TIMING),
      D("TickWorst_ns", timing.worst_ns, U16, PROTO_DIAG_TIMING),
      D("ClockSource", timing.clock, U8, PROTO_DIAG_TIMING),
      D("CanState", can.state, U8, PROTO_DIAG_CAN),
      D("TEC", can.tec, U8, PROTO_DIAG_CAN),
      D("REC", can.rec, U8, PROTO_DIAG_CAN),
      D("BusOffCount", can.bus_off, U16, PROTO_DIAG_CAN),
      D("RxOverflow", queues.rx_overflow, U16, PROTO_DIAG_QUEUES),
      D("TxOverflow", queues.tx_overflow, U16, PROTO_DIAG_QUEUES),
      D("TxFailed", queues.tx_failed, U16, PROTO_DIAG_QUEUES),
      D("RxFifoOverruns", queues.fifo_overruns, U8, PROTO_DIAG_QUEUES),
      D("Uptime_s", run.uptime_s, U32, PROTO_DIAG_RUN),
      DB("TickRunning", 0),
      DB("WatchdogOk", 1),
      DB("MainLoopStalled", 2),
      DB("CanStarted", 3)}},
    /* the block transfer: TransferControl multiplexed by Op (only Begin has fields) */
    {PROTO_TRANSFER_CONTROL,
     {F("Op", xfer_control.op, U8),
      X("Target", xfer_control.target, U8),
      X("TotalLength", xfer_control.length, U32),
      X("TotalCrc32", xfer_control.crc32, U32),
      {"ReadTarget", offsetof(proto_msg, u.xfer_control.target), U8, PROTO_XFER_READ, 0},
      {"FirstSegment", offsetof(proto_msg, u.xfer_control.length), U32, PROTO_XFER_READ, 0},
      {"Count", offsetof(proto_msg, u.xfer_control.count), U8, PROTO_XFER_READ, 0}}},
    {PROTO_READ_DATA, {F("Segment", xfer_data.segment, U16), F("Data", xfer_data.data, B48)}},
    {PROTO_TRANSFER_DATA, {F("Segment", xfer_data.segment, U16), F("Data", xfer_data.data, B48)}},
    {PROTO_TRANSFER_ACK,
     {F("State", xfer_ack.state, U8), F("Target", xfer_ack.target, U8), F("NextSegment", xfer_ack.next_segment, U16),
      F("Error", xfer_ack.error, U8), F("Detail", xfer_ack.detail, U8), F("Window", xfer_ack.window, U8)}},
    /* the closed loop and the tracked resonance */
    {PROTO_SET_SPEED,
     {F("Speed_mm_s", setpoint.value, U16), F("Frequency_Hz", setpoint.freq_cHz, U16),
      F("RampTime_ms", setpoint.ramp_ms, U16)}},
    {PROTO_SET_AMPLITUDE,
     {F("Amplitude_um", setpoint.value, U16), F("Frequency_Hz", setpoint.freq_cHz, U16),
      F("RampTime_ms", setpoint.ramp_ms, U16)}},
    {PROTO_SET_FEED_RATE,
     {F("Rate_per_min", setpoint.value, U16), F("Frequency_Hz", setpoint.freq_cHz, U16),
      F("RampTime_ms", setpoint.ramp_ms, U16)}},
    {PROTO_FEED_RATE_STATUS,
     {F("Rate_per_min", feed_rate.per_min_c, U16), F("GateSpeed_mm_s", feed_rate.speed_cmm_s, S16),
      F("Correction", feed_rate.corr_e4, U16), FB("Active", feed_rate.flags, 0), FB("Saturated", feed_rate.flags, 1),
      FB("Counting", feed_rate.flags, 2), FB("GateBranch", feed_rate.flags, 3), FB("Measuring", feed_rate.flags, 4),
      F("Pitch_mm", feed_rate.pitch_mm, U8)}},
    {PROTO_STATUS_EXT,
     {F("Mode", status_ext.mode, U8), FB("Saturated", status_ext.flags, 0), FB("GuardLimited", status_ext.flags, 1),
      FB("SensorFallback", status_ext.flags, 2), FB("ResonanceTracked", status_ext.flags, 3),
      FB("ModelDisagrees", status_ext.flags, 4), FB("PlantChanged", status_ext.flags, 5),
      FB("TrackFull", status_ext.flags, 6), FB("TrackSensorStuck", status_ext.flags, 7),
      F("Resonance_Hz", status_ext.resonance_cHz, U16), F("Setpoint", status_ext.setpoint, U16),
      F("MeasAmplitude_um", status_ext.meas_amplitude_cum, U16)}},
    {PROTO_INFO_REQUEST, {F("Page", info_page, U8)}},
    {PROTO_DEVICE_INFO,
     {F("Page", info.page, U8),
      IN("TickRate_Hz", identity.tick_hz, U32, PROTO_INFO_IDENTITY),
      IN("Pages", identity.pages, U8, PROTO_INFO_IDENTITY),
      TEXT7("VersionChar", , PROTO_INFO_VERSION_A),
      {"VersionChar7", offsetof(proto_msg, u.info.p.text) + 0, U8, PROTO_INFO_VERSION_B, 0},
      {"VersionChar8", offsetof(proto_msg, u.info.p.text) + 1, U8, PROTO_INFO_VERSION_B, 0},
      {"VersionChar9", offsetof(proto_msg, u.info.p.text) + 2, U8, PROTO_INFO_VERSION_B, 0},
      {"VersionChar10", offsetof(proto_msg, u.info.p.text) + 3, U8, PROTO_INFO_VERSION_B, 0},
      {"VersionChar11", offsetof(proto_msg, u.info.p.text) + 4, U8, PROTO_INFO_VERSION_B, 0},
      {"VersionChar12", offsetof(proto_msg, u.info.p.text) + 5, U8, PROTO_INFO_VERSION_B, 0},
      {"VersionChar13", offsetof(proto_msg, u.info.p.text) + 6, U8, PROTO_INFO_VERSION_B, 0},
      TEXT7("BoardChar", , PROTO_INFO_BOARD_A),
      {"BoardChar7", offsetof(proto_msg, u.info.p.text) + 0, U8, PROTO_INFO_BOARD_B, 0},
      {"BoardChar8", offsetof(proto_msg, u.info.p.text) + 1, U8, PROTO_INFO_BOARD_B, 0},
      {"BoardChar9", offsetof(proto_msg, u.info.p.text) + 2, U8, PROTO_INFO_BOARD_B, 0},
      {"BoardChar10", offsetof(proto_msg, u.info.p.text) + 3, U8, PROTO_INFO_BOARD_B, 0},
      {"BoardChar11", offsetof(proto_msg, u.info.p.text) + 4, U8, PROTO_INFO_BOARD_B, 0},
      {"BoardChar12", offsetof(proto_msg, u.info.p.text) + 5, U8, PROTO_INFO_BOARD_B, 0},
      {"BoardChar13", offsetof(proto_msg, u.info.p.text) + 6, U8, PROTO_INFO_BOARD_B, 0},
      IB("SetStored", 0),
      IB("BootFallback", 1),
      IN("StoredState", set.stored_state, U8, PROTO_INFO_SET),
      IN("SetId", set.set_id, U32, PROTO_INFO_SET),
      IN("Resonance_Hz", set_crc.resonance_cHz, U32, PROTO_INFO_SET_CRC),
      IN("SetCrc", set_crc.crc, U32, PROTO_INFO_SET_CRC),
      /* the board and the boot mode */
      IN("BoardId", identity.board_id, U8, PROTO_INFO_IDENTITY),
      IN("Mode", identity.mode, U8, PROTO_INFO_IDENTITY),
      SLOT_FIELDS("A", PROTO_INFO_SLOT_A),
      SLOT_FIELDS("B", PROTO_INFO_SLOT_B),
      TEXT14("SlotAVerChar", PROTO_INFO_SLOT_A_VER_A, PROTO_INFO_SLOT_A_VER_B),
      TEXT14("SlotBVerChar", PROTO_INFO_SLOT_B_VER_A, PROTO_INFO_SLOT_B_VER_B),
      /* the board's key and its minimum security counter */
      IN("KeyId0", key.id[0], U8, PROTO_INFO_KEY),
      IN("KeyId1", key.id[1], U8, PROTO_INFO_KEY),
      IN("KeyId2", key.id[2], U8, PROTO_INFO_KEY),
      IN("KeyId3", key.id[3], U8, PROTO_INFO_KEY),
      IN("KeyId4", key.id[4], U8, PROTO_INFO_KEY),
      IN("KeyId5", key.id[5], U8, PROTO_INFO_KEY),
      IN("KeyId6", key.id[6], U8, PROTO_INFO_KEY),
      IN("KeyId7", security.id_last, U8, PROTO_INFO_SECURITY),
      IN("SecurityCounter", security.min_counter, U32, PROTO_INFO_SECURITY),
      {"KeyPresent", offsetof(proto_msg, u.info.p.security.flags), BIT, PROTO_INFO_SECURITY, 0},
      /* the serial, its pages paired by the check */
      IN("Serial0", serial[0], U8, PROTO_INFO_SERIAL_A),
      IN("Serial1", serial[1], U8, PROTO_INFO_SERIAL_A),
      IN("Serial2", serial[2], U8, PROTO_INFO_SERIAL_A),
      IN("Serial3", serial[3], U8, PROTO_INFO_SERIAL_A),
      IN("Serial4", serial[4], U8, PROTO_INFO_SERIAL_A),
      IN("Serial5", serial[5], U8, PROTO_INFO_SERIAL_A),
      IN("Serial6", serial[6], U8, PROTO_INFO_SERIAL_A),
      IN("Serial7", serial[0], U8, PROTO_INFO_SERIAL_B),
      IN("Serial8", serial[1], U8, PROTO_INFO_SERIAL_B),
      IN("Serial9", serial[2], U8, PROTO_INFO_SERIAL_B),
      IN("Serial10", serial[3], U8, PROTO_INFO_SERIAL_B),
      IN("Serial11", serial[4], U8, PROTO_INFO_SERIAL_B),
      IN("SerialCheck", serial[5], LE16, PROTO_INFO_SERIAL_B)}},
    /* the Action (bits 0-3) and its Form (bits 4-7: 0, or 0xA all nodes) */
    {PROTO_BOOT_COMMAND,
     {{"Action", offsetof(proto_msg, u.action), NIB, ANY_PAGE, 0},
      {"Form", offsetof(proto_msg, u.action), NIB, ANY_PAGE, 4}}},
    {PROTO_RECIPE_COMMAND,
     {F("Op", recipe.op, U8), RNAME, RPAGES, RN("WriteSlot", slot, U8, 5), RN("SaveSlot", slot, U8, 6),
      RN("SaveRampTime_ms", ramp_ms, U16, 6), RN("SelectSlot", slot, U8, 7), RN("DeleteSlot", slot, U8, 8),
      RN("ReadSlot", slot, U8, 9)}},
    /* a node id by serial: multiplexed by Op (1 Select, 2 Assign) */
    {PROTO_NODE_ASSIGN,
     {F("Op", node_assign.op, U8),
      NA("Serial0", 0, 1),
      NA("Serial1", 1, 1),
      NA("Serial2", 2, 1),
      NA("Serial3", 3, 1),
      NA("Serial4", 4, 1),
      NA("Serial5", 5, 1),
      NA("Serial6", 6, 1),
      NA("Serial7", 0, 2),
      NA("Serial8", 1, 2),
      NA("Serial9", 2, 2),
      NA("Serial10", 3, 2),
      NA("Serial11", 4, 2),
      {"NewNode", offsetof(proto_msg, u.node_assign.node), U8, 2, 0}}},
    {PROTO_RECIPE_INFO,
     {F("Page", recipe.op, U8),
      F("Slot", recipe.slot, U8),
      RNAME,
      {"Used", offsetof(proto_msg, u.recipe.flags), BIT, 2, 0},
      {"Selected", offsetof(proto_msg, u.recipe.flags), BIT, 2, 1},
      RPAGES}},
};
#define NLAYOUTS (sizeof LAYOUTS / sizeof LAYOUTS[0])

static const layout *by_cmd(unsigned cmd)
{
    for (size_t i = 0; i < NLAYOUTS; i++) {
        if (LAYOUTS[i].cmd == cmd) {
            return &LAYOUTS[i];
        }
    }
    return NULL;
}

static const layout *by_name(const char *name)
{
    for (size_t i = 0; i < NLAYOUTS; i++) {
        if (!strcmp(proto_cmd_name(LAYOUTS[i].cmd), name)) {
            return &LAYOUTS[i];
        }
    }
    return NULL;
}

static long long get_field(const proto_msg *m, const field *f)
{
    const char *p = (const char *)m + f->offset;
    switch (f->type) {
    case U8:
        return *(const uint8_t *)p;
    case U16:
        return *(const uint16_t *)p;
    case S16:
        return *(const int16_t *)p;
    case S8:
        return *(const int8_t *)p;
    case U32:
        return *(const uint32_t *)p;
    case BIT:
        return (*(const uint8_t *)p >> f->bit) & 1u;
    case L3:
        return *(const uint8_t *)p & 7u;
    case NIB:
        return (*(const uint8_t *)p >> f->bit) & 15u;
    case LE16:
        return ((const uint8_t *)p)[0] | ((const uint8_t *)p)[1] << 8;
    case B48: {
        long long v = 0;
        for (int i = 5; i >= 0; i--) {
            v = v << 8 | ((const uint8_t *)p)[i];
        }
        return v;
    }
    default:
        return *(const int32_t *)p;
    }
}

/* 0, or -1 if v does not fit the field's type. */
static int set_field(proto_msg *m, const field *f, long long v)
{
    char *p = (char *)m + f->offset;
    switch (f->type) {
    case U8:
        if (v < 0 || v > 0xFF) {
            return -1;
        }
        *(uint8_t *)p = (uint8_t)v;
        return 0;
    case U16:
        if (v < 0 || v > 0xFFFF) {
            return -1;
        }
        *(uint16_t *)p = (uint16_t)v;
        return 0;
    case S8:
        if (v < -128 || v > 127) {
            return -1;
        }
        *(int8_t *)p = (int8_t)v;
        return 0;
    case S16:
        if (v < -32768 || v > 32767) {
            return -1;
        }
        *(int16_t *)p = (int16_t)v;
        return 0;
    case U32:
        if (v < 0 || v > 0xFFFFFFFFLL) {
            return -1;
        }
        *(uint32_t *)p = (uint32_t)v;
        return 0;
    case LE16:
        if (v < 0 || v > 0xFFFF) {
            return -1;
        }
        ((uint8_t *)p)[0] = (uint8_t)v;
        ((uint8_t *)p)[1] = (uint8_t)(v >> 8);
        return 0;
    case B48:
        if (v < 0 || v > 0xFFFFFFFFFFFFLL) {
            return -1;
        }
        for (int i = 0; i < 6; i++) {
            ((uint8_t *)p)[i] = (uint8_t)(v >> (8 * i));
        }
        return 0;
    case L3:
        if (v < 0 || v > 7) {
            return -1;
        }
        *(uint8_t *)p = (uint8_t)((*(uint8_t *)p & ~7u) | (unsigned)v);
        return 0;
    case NIB:
        if (v < 0 || v > 15) {
            return -1;
        }
        *(uint8_t *)p = (uint8_t)((*(uint8_t *)p & ~(15u << f->bit)) | (unsigned)v << f->bit);
        return 0;
    case BIT:
        if (v < 0 || v > 1) {
            return -1;
        }
        *(uint8_t *)p = (uint8_t)((*(uint8_t *)p & ~(1u << f->bit)) | (unsigned)v << f->bit);
        return 0;
    default:
        if (v < -2147483648LL || v > 2147483647LL) {
            return -1;
        }
        *(int32_t *)p = (int32_t)v;
        return 0;
    }
}

static void do_list(void)
{
    for (size_t i = 0; i < NLAYOUTS; i++) {
        const layout *l = &LAYOUTS[i];
        printf("msg %s %u %d", proto_cmd_name(l->cmd), l->cmd, proto_dlc(l->cmd));
        for (int k = 0; k < MAX_FIELDS && l->f[k].name; k++) {
            printf(" %s", l->f[k].name);
        }
        printf("\n");
    }
    for (uint32_t i = 0; cfg_describe(i); i++) {
        printf("param %u %s\n", (unsigned)i, cfg_describe(i)->name);
    }
    /* the firmware's enumerations, as host-sim names them */
    for (unsigned i = 0; strcmp(name_state(i), "unknown"); i++) {
        printf("state %u %s\n", i, name_state(i));
    }
    /* every named reason (the numbers left free are skipped) */
    for (unsigned i = 0; i < 64; i++) {
        if (strcmp(name_reject(i), "unknown") != 0) {
            printf("reason %u %s\n", i, name_reject(i));
        }
    }
    printf("end\n");
}

static void do_encode(char *args)
{
    char *save;
    char *node_s = strtok_r(args, " ", &save), *name = strtok_r(NULL, " ", &save);
    const layout *l = name ? by_name(name) : NULL;
    if (!node_s || !l) {
        printf("error unknown message\n");
        return;
    }
    proto_msg m;
    memset(&m, 0, sizeof m);
    m.cmd = (uint8_t)l->cmd;
    m.node = (uint8_t)atoi(node_s);
    for (char *kv; (kv = strtok_r(NULL, " ", &save));) {
        char *eq = strchr(kv, '=');
        if (!eq) {
            printf("error bad argument %s\n", kv);
            return;
        }
        *eq = '\0';
        const field *f = NULL;
        for (int k = 0; k < MAX_FIELDS && l->f[k].name; k++) {
            if (!strcmp(l->f[k].name, kv)) {
                f = &l->f[k];
            }
        }
        if (!f || set_field(&m, f, strtoll(eq + 1, NULL, 10))) {
            printf("error bad signal %s\n", kv);
            return;
        }
    }
    hal_can_frame fr;
    if (proto_encode(&m, &fr)) {
        printf("error does not encode\n");
        return;
    }
    printf("ok %u ", (unsigned)fr.id);
    for (int i = 0; i < fr.len; i++) {
        printf("%02X", fr.data[i]);
    }
    printf("\n");
}

static void do_decode(char *args)
{
    char *save;
    char *id_s = strtok_r(args, " ", &save), *hex = strtok_r(NULL, " ", &save);
    if (!id_s) {
        printf("error no id\n");
        return;
    }
    hal_can_frame fr;
    memset(&fr, 0, sizeof fr);
    fr.id = (uint32_t)strtoul(id_s, NULL, 10);
    size_t n = hex ? strlen(hex) / 2 : 0;
    if (n > 8) {
        printf("error too long\n");
        return;
    }
    for (size_t i = 0; i < n; i++) {
        char b[3] = {hex[2 * i], hex[2 * i + 1], 0};
        fr.data[i] = (uint8_t)strtoul(b, NULL, 16);
    }
    fr.len = (uint8_t)n;
    proto_msg m;
    fw_status r = proto_decode(&fr, &m);
    if (r != FW_OK) {
        printf("reject %d\n", (int)r);
        return;
    }
    const layout *l = by_cmd(m.cmd);
    printf("ok %u %s", m.node, proto_cmd_name(m.cmd));
    /* the multiplexor's value: Diag's Page, TransferControl's Op */
    int mux = m.cmd == PROTO_DIAG                                           ? m.u.diag.page
              : m.cmd == PROTO_TRANSFER_CONTROL                             ? m.u.xfer_control.op
              : m.cmd == PROTO_DEVICE_INFO                                  ? m.u.info.page
              : m.cmd == PROTO_RECIPE_COMMAND || m.cmd == PROTO_RECIPE_INFO ? m.u.recipe.op
              : m.cmd == PROTO_NODE_ASSIGN                                  ? m.u.node_assign.op
                                                                            : ANY_PAGE;
    for (int k = 0; k < MAX_FIELDS && l->f[k].name; k++) {
        if (l->f[k].page == ANY_PAGE || l->f[k].page == mux) {
            printf(" %s=%lld", l->f[k].name, get_field(&m, &l->f[k]));
        }
    }
    printf("\n");
}

int main(void)
{
    char line[512];
    while (fgets(line, sizeof line, stdin)) {
        line[strcspn(line, "\r\n")] = '\0';
        if (!strcmp(line, "list")) {
            do_list();
        } else if (!strncmp(line, "encode ", 7)) {
            do_encode(line + 7);
        } else if (!strncmp(line, "decode ", 7)) {
            do_decode(line + 7);
        } else {
            printf("error unknown command\n");
        }
        fflush(stdout);
    }
    return 0;
}
