/* messages.h - the feeder's CAN messages as C: the numbers of the wire
 * (each message's cmd, the node ids, the pages, ops, flags and reasons),
 * the fields of each message layout as a type (proto_msg holds one of
 * them), and each layout's pair of coders, one per messages.def row's fn.
 * protocol.h has the wire's table (cmd, direction, length, every field's
 * offset, width and scale) and the codec's entry points; docs/protocol.md
 * the meaning of every field.
 *
 * The coders are in three files, by who sends the message:
 * command_codec.c (host -> feeder; with ParamValue and ReadData, which
 * share SetParam's and TransferData's layouts), report_codec.c (feeder ->
 * host) and recipe_codec.c (RecipeCommand and RecipeInfo, which share
 * their pages); assign.h has NodeAssign's and the serial's. Pure: no
 * state, no I/O; any context. */
#ifndef FW_PROTO_MESSAGES_H
#define FW_PROTO_MESSAGES_H

#include <stdint.h>

#include "firmware/base/status.h"
#include "firmware/proto/assign.h"

enum {
    PROTO_NODE_BROADCAST = 0,
    PROTO_NODE_MIN = 1,
    PROTO_NODE_MAX = 63,
    PROTO_CMD_BITS = 5,
    PROTO_CMD_MASK = 0x1F,
    PROTO_NODE_MASK = 0x7E0,      /* the node's bits of an identifier */
    PROTO_TO_FEEDER_LIMIT = 0x10, /* cmd below: host -> feeder */
    PROTO_RX_PER_POLL = 8,        /* frames handled per protocol_poll() */
};

/* The messages' identifiers (messages.def's rows). */
typedef enum {
#define PROTO_MSG(cmd, name, id, type, member, fn, dlc, to) id = cmd,
#include "firmware/proto/messages.def"
#undef PROTO_MSG
} proto_cmd;

/* Who receives a message, at which identifier (messages.def's to, as
 * PROTO_TO_<to>): PROTO_AT_ONE, a command at one node's own id;
 * PROTO_AT_ALL, a command at node 0 (to every node); neither, a feeder's
 * report (the host receives it). */
enum {
    PROTO_AT_ONE = 1,
    PROTO_AT_ALL = 2,
    PROTO_TO_HOST = 0,
    PROTO_TO_ONE = PROTO_AT_ONE,
    PROTO_TO_ALL = PROTO_AT_ALL,
    PROTO_TO_ONE_OR_ALL = PROTO_AT_ONE | PROTO_AT_ALL,
};

/* ---- device information (InfoRequest / DeviceInfo) ---- */
/* InfoRequest.Page / DeviceInfo.Page */
enum {
    PROTO_INFO_IDENTITY = 0,      /* tick rate, page count */
    PROTO_INFO_VERSION_A = 1,     /* firmware version string, chars 0..6 */
    PROTO_INFO_VERSION_B = 2,     /* chars 7..13 */
    PROTO_INFO_BOARD_A = 3,       /* hal_board_name(), chars 0..6 */
    PROTO_INFO_BOARD_B = 4,       /* chars 7..13 */
    PROTO_INFO_SET = 5,           /* the active coefficient set: flags, stored state, id */
    PROTO_INFO_SET_CRC = 6,       /* its resonance and CRC */
    PROTO_INFO_SLOT_A = 7,        /* image slot A's state, body CRC, commit */
    PROTO_INFO_SLOT_B = 8,        /* slot B's */
    PROTO_INFO_SLOT_A_VER_A = 9,  /* slot A's header version, chars 0..6 */
    PROTO_INFO_SLOT_A_VER_B = 10, /* chars 7..13 */
    PROTO_INFO_SLOT_B_VER_A = 11, /* slot B's */
    PROTO_INFO_SLOT_B_VER_B = 12,
    PROTO_INFO_KEY = 13,      /* the board's signing key: its id's bytes 0..6 */
    PROTO_INFO_SECURITY = 14, /* the id's byte 7, the minimum security counter, the key's flags */
    PROTO_INFO_SERIAL_A = 15, /* the serial (hal_board_uid, 12 bytes): bytes 0..6 */
    PROTO_INFO_SERIAL_B = 16, /* bytes 7..11 and the pairing check of bytes 0..6 (u16 at 6) */
    PROTO_INFO_PAGES = 17,
    /* InfoRequest's page: bits 0-4 (bits 5-7 reserved, zero); a firmware
     * of 15 pages had bits 0-3 and refused bit 4 (BadValue), so a host
     * asks only for the pages the Identity page counts */
    PROTO_INFO_PAGE_MASK = 0x1F,
    PROTO_INFO_TEXT = 7, /* characters per text page (NUL-padded, not terminated) */
};
/* DeviceInfo IDENTITY page, Mode */
enum { PROTO_MODE_APPLICATION = 0, PROTO_MODE_BOOTLOADER = 1 };
/* Heartbeat.State of the bootloader (after sup_state's 0..4) */
enum { PROTO_HB_STATE_BOOTLOADER = 5 };
/* DeviceInfo SLOT pages, SlotFlags: bits 0-2 State (hal_image_state), then */
#define PROTO_SLOT_STATE_MASK 0x07u
#define PROTO_SLOT_RUNNING    0x08u /* this image runs from it */
#define PROTO_SLOT_WRITABLE   0x10u /* the board can write it */
#define PROTO_SLOT_TARGET     0x20u /* an update goes there */
#define PROTO_SLOT_FLAG_MASK  0x3Fu

/* DeviceInfo KEY and SECURITY pages: the key id (hal_image.h: the first 8
 * bytes of SHA-512 of the Ed25519 public key the board's bootloader
 * verifies with) split 7 + 1, and SecFlags */
enum { PROTO_INFO_KEY_BYTES = 7 };
#define PROTO_SEC_KEY       0x01u /* the board has a key (none: every update is refused, Signature) */
#define PROTO_SEC_FLAG_MASK 0x01u

/* DeviceInfo SET page, SetFlags bits */
#define PROTO_SET_STORED        0x01u /* a stored set runs (else the built-in) */
#define PROTO_SET_BOOT_FALLBACK 0x02u /* an activated stored set was refused at boot */
#define PROTO_SET_FLAG_MASK     0x03u
/* DeviceInfo SET page, StoredState (coeff_store.h: coeff_stored_state) */
enum { PROTO_STORED_NONE = 0, PROTO_STORED_VALID = 1, PROTO_STORED_ACTIVE = 2, PROTO_STORED_WRITING = 3 };

typedef struct {
    uint8_t page; /* PROTO_INFO_* */
    union {
        struct {
            uint32_t tick_hz; /* the control tick's rate */
            uint8_t pages;    /* PROTO_INFO_PAGES */
            uint8_t board_id; /* HAL_IMAGE_BOARD_*: which board's images it runs */
            uint8_t mode;     /* PROTO_MODE_* */
        } identity;
        struct {
            uint8_t flags;     /* PROTO_SLOT_* and the state in bits 0-2 */
            uint32_t body_crc; /* the header's body CRC-32 (0 if EMPTY) */
            uint16_t commit;   /* the commit's low 16 bits (0 none) */
        } slot;
        char text[PROTO_INFO_TEXT]; /* VERSION_*, BOARD_*, SLOT_*_VER_* */
        struct {
            uint8_t flags;        /* PROTO_SET_* */
            uint8_t stored_state; /* coeff_stored_state (coeff_store.h): 0 none, 1 valid, 2 active, 3 writing */
            uint32_t set_id;      /* the active set's id (the built-in: its payload CRC) */
        } set;
        struct {
            uint32_t resonance_cHz; /* the active set's first resonance, 0.01 Hz (24 bits) */
            uint32_t crc;           /* the active set's payload CRC-32 */
        } set_crc;
        struct {
            uint8_t id[PROTO_INFO_KEY_BYTES]; /* the key id's bytes 0..6 (all zero without a key) */
        } key;
        /* SERIAL_A: the serial's bytes 0..6; SERIAL_B: bytes 7..11, then
         * proto_serial_check of bytes 0..6, u16 little-endian (the codec
         * copies the 7 bytes as KEY's, which it overlays) */
        uint8_t serial[PROTO_INFO_KEY_BYTES];
        struct {
            uint8_t id_last;      /* the key id's byte 7 */
            uint32_t min_counter; /* the minimum security counter an image must carry */
            uint8_t flags;        /* PROTO_SEC_* */
        } security;
    } p;
} proto_info;

/* DiagRequest.Page / Diag.Page */
enum {
    PROTO_DIAG_RESET = 0,  /* why the last run ended */
    PROTO_DIAG_TIMING = 1, /* the tick's overruns and worst time, the clock */
    PROTO_DIAG_CAN = 2,    /* the controller's error state and counters */
    PROTO_DIAG_QUEUES = 3, /* frames lost in the queues */
    PROTO_DIAG_RUN = 4,    /* uptime and the set-up results */
    PROTO_DIAG_PAGES = 5,
    PROTO_DIAG_PAGE_MASK = 0x0F, /* bits 4-7 of the page byte are reserved (zero) */
};

/* Diag RUN page, Health bits */
#define PROTO_HEALTH_TICK_RUNNING 0x01u /* hal_tick_start succeeded */
#define PROTO_HEALTH_WATCHDOG_OK  0x02u /* hal_watchdog_start succeeded */
#define PROTO_HEALTH_MAIN_STALLED 0x04u /* the tick saw the main loop stall: reset coming */
#define PROTO_HEALTH_CAN_STARTED  0x08u /* hal_can_start succeeded */
#define PROTO_HEALTH_MASK         0x0Fu

/* Enable.Run */
enum { PROTO_RUN_STOP = 0, PROTO_RUN_START = 1, PROTO_RUN_KEEP = 2 };
/* BootCommand.Action (bits 0-3; bits 4-7 zero): what update.h and the
 * bootloader (boot_core.h) do with each */
enum {
    PROTO_BOOT_RESET = 1,    /* reset: a PENDING image then starts on trial */
    PROTO_BOOT_STAY = 2,     /* reset into the bootloader and stay there */
    PROTO_BOOT_ROLLBACK = 3, /* reject the running image: the other CONFIRMED one runs */
    PROTO_BOOT_BOOT = 4,     /* bootloader only: run the image now */
    PROTO_BOOT_ACTION_MASK = 0x0F,
    /* bits 4-7 of the all-nodes form: Reset, Stay, Rollback and Boot reach
     * every node only when broadcast in this form, never by a plain
     * broadcast (a host that broadcasts to operate the feeders can not
     * reset them all by mistake) */
    PROTO_BOOT_ALL_NODES = 0xA0,
};
/* ConfigCommand.Action */
enum {
    PROTO_ACTION_SAVE = 1,
    PROTO_ACTION_RESET_DEFAULTS = 2,
    PROTO_ACTION_USE_STORED_COEFFS = 3,  /* IDLE only: activate the stored set (coeff_set_activate) */
    PROTO_ACTION_USE_BUILTIN_COEFFS = 4, /* IDLE only: back to the built-in set */
};

typedef struct {
    uint8_t run;          /* PROTO_RUN_*: 0 ramp down and stop, 1 run, 2 leave as is */
    uint8_t clear_faults; /* 0 or 1 */
} proto_enable;

typedef struct {
    uint16_t voltage_dV; /* amplitude, 0.1 V (0..Vmax) */
    uint16_t freq_cHz;   /* 0.01 Hz (f_min..f_max, below the resonance guard) */
    uint16_t ramp_ms;    /* 0 = as fast as the slew limits allow; <= 60000 */
} proto_set_drive;

typedef struct {
    uint8_t heartbeat; /* 1: answer with a Heartbeat now */
    uint8_t status;    /* 1: answer with a Status now */
} proto_hb_request;

typedef struct {
    uint8_t index; /* cfg_index */
    int32_t value; /* the parameter's own unit (config.h) */
} proto_param;     /* SetParam, ParamValue; GetParam uses index only */

typedef struct {
    uint8_t state;       /* sup_state (0..5; byte 0's bits 0-6) */
    uint16_t faults;     /* SUP_FAULT_* | SUP_FLAG_* */
    uint8_t last_reject; /* fw_status of the last CommandReject; 0 none (cleared by ClearFaults) */
    uint8_t counter;     /* +1 per Heartbeat sent (wraps): lost ones show */
    uint8_t track_full;  /* 1: the track control holds the drive (byte 0's bit 7) */
} proto_heartbeat;

typedef struct {
    uint8_t command; /* the cmd of the frame answered */
    uint8_t reason;  /* fw_status (CommandReject only) */
} proto_answer;      /* CommandReject, CommandAck */

typedef struct {
    uint16_t voltage_dV;    /* applied (ramped) amplitude, 0.1 V */
    uint16_t freq_cHz;      /* applied (ramped) frequency, 0.01 Hz */
    uint16_t amplitude_cum; /* observer's platform amplitude, 0.01 um (saturates; 0 without the sensor) */
    int16_t speed_cmm_s;    /* estimated part speed, 0.01 mm/s, signed (saturates) */
} proto_status;

/* SetSpeed / SetAmplitude (regulator.h) */
typedef struct {
    uint16_t value;    /* SetSpeed: 0.01 mm/s; SetAmplitude: 0.01 um */
    uint16_t freq_cHz; /* 0.01 Hz, as SetDrive's */
    uint16_t ramp_ms;  /* the frequency's ramp, as SetDrive's */
} proto_setpoint;

/* FeedRateStatus (feed_rate.h, gate.h): sent with each Status while a
 * feed rate runs or the gates measure (gate_dist_dmm set) */
#define PROTO_FEED_RATE_FLAGS_MASK 0x1Fu /* FEED_RATE_* (feed_rate.h): */
#define PROTO_FR_ACTIVE            0x01u /* a feed rate runs (SetFeedRate) */
#define PROTO_FR_SATURATED         0x02u /* it is not reachable within the limits */
#define PROTO_FR_COUNTING          0x04u /* the count has begun */
#define PROTO_FR_BRANCH            0x08u /* the estimate follows the gates' branch (another motion than the model's) */
#define PROTO_FR_MEASURING         0x10u /* the gates measure the speed */
typedef struct {
    uint16_t per_min_c;  /* parts per minute at the track-end gate, last 30 s, 0.01 */
    int16_t speed_cmm_s; /* the gates' speed, 0.01 mm/s; -1: none */
    uint16_t corr_e4;    /* the estimator's correction k, 1/10000 */
    uint8_t flags;       /* PROTO_FEED_RATE_FLAGS_MASK */
    uint8_t pitch_mm;    /* the pitch in use, mm (saturates; 0 unknown) */
} proto_feed_rate;

/* StatusExt.Flags: REG_FLAG_* (regulator.h) in bits 0-5; bits 6-7 the
 * track control's (track_control.h) */
#define PROTO_STATUS_EXT_FLAGS_MASK 0xFFu
#define PROTO_EXT_SATURATED         0x01u /* the setpoint is not reachable within the limits */
#define PROTO_EXT_GUARD_LIMITED     0x02u /* the frequency is held at the resonance guard */
#define PROTO_EXT_SENSOR_FALLBACK   0x04u /* the sensor failed while regulating: open loop */
#define PROTO_EXT_TRACKED_VALID     0x08u /* Resonance_Hz is the tracked resonance (else the set's) */
#define PROTO_EXT_MODEL_DISAGREES   0x10u /* the loop reached the model envelope's edge: sensor and model disagree */
#define PROTO_EXT_PLANT_CHANGED     0x20u /* the tracked resonance moved from the set's: commission again */
/* StatusExt.MeasAmplitude_um: not available (no sensor, or no drive
 * frequency: outputs off); a measured value saturates one below */
#define PROTO_MEAS_AMP_NONE         0xFFFFu
#define PROTO_EXT_TRACK_FULL        0x40u /* the track is full: the track control holds the drive */
#define PROTO_EXT_TRACK_STUCK       0x80u /* a track sensor is stuck (blocked for track_stuck_ms) */
/* StatusExt.Mode (regulator.h: reg_mode) */
enum { PROTO_LOOP_OPEN = 0, PROTO_LOOP_SPEED = 1, PROTO_LOOP_AMPLITUDE = 2 };
typedef struct {
    uint8_t mode;                /* reg_mode: 0 open loop, 1 speed, 2 amplitude */
    uint8_t flags;               /* REG_FLAG_*: saturated, guard-limited, sensor fallback, tracked valid,
                                    model disagrees, plant changed */
    uint16_t resonance_cHz;      /* the resonance the guard protects (tracked if valid), 0.01 Hz */
    uint16_t setpoint;           /* 0.01 mm/s (speed) or 0.01 um (amplitude); 0 in open loop */
    uint16_t meas_amplitude_cum; /* the accelerometer's platform amplitude, 0.01 um (saturates at 0xFFFE);
                                    PROTO_MEAS_AMP_NONE: not available */
} proto_status_ext;

/* Diag: one page per frame. Counters saturate at their field. */
typedef struct {
    uint8_t page; /* PROTO_DIAG_* */
    union {
        struct {
            uint8_t cause;     /* HAL_RESET_* of the reset before this run */
            uint8_t exception; /* the CPU fault's exception number, 0xFF none (hal_fault_exception) */
            uint32_t pc;       /* its faulting PC, 0 unknown */
        } reset;
        struct {
            uint32_t overruns; /* ticks that overran since start */
            uint16_t worst_ns; /* the longest tick, ns (saturates; 0 not measured) */
            uint8_t clock;     /* HAL_CLOCK_* */
        } timing;
        struct {
            uint8_t state;    /* hal_can_state */
            uint8_t tec, rec; /* transmit / receive error counters */
            uint16_t bus_off; /* bus-off events since start */
        } can;
        struct {
            uint16_t rx_overflow;  /* received frames lost (queue full, FIFO overrun) */
            uint16_t tx_overflow;  /* frames refused: transmit queue full or stopped */
            uint16_t tx_failed;    /* frames the controller gave up on */
            uint8_t fifo_overruns; /* of rx_overflow: controller FIFO overruns (saturates at 255) */
        } queues;
        struct {
            uint32_t uptime_s; /* since start (wraps with the tick count: 29.8 h at 40 kHz) */
            uint8_t health;    /* PROTO_HEALTH_* */
        } run;
    } p;
} proto_diag;

/* ---- the recipes (RecipeCommand / RecipeInfo; app/recipes.h) ----
 * RecipeCommand.Op, and RecipeInfo.Page for 1..4 (the same fields):
 *   1 NAME_A   1..7 the name's characters 0-6 (NUL-padded)
 *   2 NAME_B   1..5 characters 7-11, 6 Flags (RecipeInfo: PROTO_RECIPE_F_*;
 *              RecipeCommand: zero), 7 zero
 *   3 DRIVE    1 Mode u8 (recipe_mode: 0 drive 0.1 V, 1 speed 0.01 mm/s,
 *              2 amplitude 0.01 um), 2 Value u16, 4 Frequency u16 0.01 Hz,
 *              6 RampTime u16 ms
 *   4 TRACK    1 TrackMode u8, 2 TrackOn u16 ms, 4 TrackOff u16 ms, 6 Coeffs
 *              u8 (0 built-in, 1 stored), 7 zero
 *   5 WRITE    the staged pages 1-4 as recipe Slot; 1..7 zero
 *   6 SAVE     the staged name, the present set point with RampTime (1 u16
 *              ms), the track parameters and the running set as Slot;
 *              3..7 zero
 *   7 SELECT   run recipe Slot's set point (a ramp to it while running)
 *   8 DELETE   empty Slot
 *   9 READ     answer RecipeInfo pages 1-4 of Slot
 * Ops 1-4 stage (Slot bits zero); NAME_A starts a new staging. Every op but
 * READ is answered by CommandAck or CommandReject. */
enum {
    PROTO_RECIPE_NAME_A = 1,
    PROTO_RECIPE_NAME_B = 2,
    PROTO_RECIPE_DRIVE = 3,
    PROTO_RECIPE_TRACK = 4,
    PROTO_RECIPE_WRITE = 5,
    PROTO_RECIPE_SAVE = 6,
    PROTO_RECIPE_SELECT = 7,
    PROTO_RECIPE_DELETE = 8,
    PROTO_RECIPE_READ = 9,
    PROTO_RECIPE_OPS = 10,
    PROTO_RECIPE_SLOTS = 16,
    PROTO_RECIPE_NAME_A_CHARS = 7,
    PROTO_RECIPE_NAME_B_CHARS = 5,
};
#define PROTO_RECIPE_F_USED     0x01u /* the slot holds a recipe */
#define PROTO_RECIPE_F_SELECTED 0x02u /* the one selected last (since start) */
#define PROTO_RECIPE_F_MASK     0x03u
typedef struct {
    uint8_t op;                        /* RecipeCommand: PROTO_RECIPE_*; RecipeInfo: the page (NAME_A..TRACK) */
    uint8_t slot;                      /* 0..15 */
    char name[7];                      /* NAME_A: characters 0-6; NAME_B: characters 7-11 in name[0..4] */
    uint8_t flags;                     /* NAME_B: PROTO_RECIPE_F_* (RecipeInfo) */
    uint8_t mode;                      /* DRIVE: recipe_mode; TRACK: track_mode */
    uint16_t value, freq_cHz, ramp_ms; /* DRIVE; SAVE: ramp_ms */
    uint16_t on_ms, off_ms;            /* TRACK */
    uint8_t coeffs;                    /* TRACK: 0 built-in, 1 stored */
} proto_recipe;

/* ---- the identification sweep (sweep.h has the meaning) ---- */
typedef struct {
    uint16_t f0_cHz, f1_cHz; /* 0.01 Hz; 0: 0.6 / 1.4 x the active resonance */
    uint16_t step_cHz;       /* 0.01 Hz; 0: 1 % of the resonance */
    uint8_t dwell_4ms;       /* settling per point, 4 ms; 0: 120 ms */
    uint8_t voltage_500mV;   /* 0.5 V; 0: 20 V (at most sweep_vmax_dV) */
} proto_sweep_start;

typedef struct {
    uint16_t freq_cHz;     /* the point's drive frequency, 0.01 Hz */
    uint32_t gain_10u;     /* |a| / |v|, 1e-5 m/s^2 per V (24 bits, saturates) */
    int16_t phase_cdeg;    /* acceleration against the drive, 0.01 deg, (-18000, 18000] */
    uint8_t voltage_500mV; /* the sweep's drive amplitude, 0.5 V */
} proto_sweep_point;

typedef struct {
    uint8_t status;          /* 0 done, 1 done without a peak in range, 2 aborted */
    uint8_t reason;          /* aborted: 1 stop, 2 fault, 3 host timeout, 4 acceleration limit, 5 sensor */
    uint16_t resonance_cHz;  /* the displacement response's peak, 0.01 Hz (0: none) */
    uint16_t peak_gain_mg;   /* gain at the peak's point, 0.001 m/s^2 per V */
    uint8_t points;          /* points measured (and sent) */
    int8_t cross_offset_dHz; /* the acceleration's +-90 deg crossing minus the peak, 0.1 Hz; -128 none */
} proto_sweep_result;

enum { PROTO_GAIN24_MAX = 0xFFFFFF };
/* SweepResult.Status, .Reason (sweep.h: SWEEP_DONE.., SWEEP_REASON_*) and
 * .CrossOffset_Hz without a crossing */
enum { PROTO_SWEEP_DONE = 0, PROTO_SWEEP_NO_PEAK = 1, PROTO_SWEEP_ABORTED = 2 };
enum {
    PROTO_SWEEP_REASON_NONE = 0,
    PROTO_SWEEP_REASON_STOP = 1,        /* Enable with Run = 0 */
    PROTO_SWEEP_REASON_FAULT = 2,       /* a latched fault */
    PROTO_SWEEP_REASON_TIMEOUT = 3,     /* the command timeout */
    PROTO_SWEEP_REASON_ACCEL_LIMIT = 4, /* the motion limit */
    PROTO_SWEEP_REASON_SENSOR = 5,      /* the accelerometer at its rail or implausible */
    PROTO_SWEEP_REASONS = 6,
};
enum { PROTO_SWEEP_NO_CROSSING = -128 };
/* ---- the block transfer (TransferControl, TransferData, TransferAck;
 * the state machine is firmware/proto/transfer.h, docs/protocol.md the exchange) ---- */

/* TransferControl.Op (bits 0-3 of byte 0; 0 and 5..15 BadValue) */
enum {
    PROTO_XFER_BEGIN = 1,    /* Target, TotalLength, TotalCrc32: start receiving */
    PROTO_XFER_END = 2,      /* all bytes sent: verify the CRC, commit */
    PROTO_XFER_ABORT = 3,    /* forget the partial transfer */
    PROTO_XFER_QUERY = 4,    /* answer a TransferAck of the state now */
    PROTO_XFER_READ = 5,     /* Target, FirstSegment (u24 at 1), Count (u8 at 4): answer ReadData frames */
    PROTO_XFER_READ_MAX = 8, /* ReadData frames per READ */
    PROTO_XFER_OP_MASK = 0x0F,
    PROTO_XFER_TARGET_MAX = 15,       /* the Target field's 4 bits */
    PROTO_XFER_LENGTH_MAX = 0xFFFFFF, /* TotalLength's 24 bits (the handler's limit is lower) */
    PROTO_XFER_SEGMENT_BYTES = 6,     /* data bytes per TransferData */
};

/* TransferAck.State (transfer.h: transfer_state) */
enum { PROTO_XFER_STATE_MAX = 3 };

typedef struct {
    uint8_t op;       /* PROTO_XFER_* */
    uint8_t target;   /* Begin: 0..15 (transfer.h: TRANSFER_TARGET_*); else 0 */
    uint32_t length;  /* Begin: total bytes, 0..2^24-1; else 0 */
    uint32_t crc32;   /* Begin: CRC-32 of all bytes (cfg_store_crc32); else 0 */
    uint8_t count;    /* Read: segments to send, 1..PROTO_XFER_READ_MAX (byte 4); else 0 */
} proto_xfer_control; /* Read: target, length = the first segment, count */

typedef struct {
    uint16_t segment;                       /* byte offset / 6 */
    uint8_t data[PROTO_XFER_SEGMENT_BYTES]; /* the last segment: zero-padded */
} proto_xfer_data;

typedef struct {
    uint8_t state;         /* transfer_state: 0 idle, 1 receiving, 2 complete, 3 error */
    uint8_t target;        /* the transfer's target (0: none since reset) */
    uint16_t next_segment; /* the next segment the feeder expects */
    uint8_t error;         /* transfer_error: why it ended (0 none) */
    uint8_t detail;        /* the sink's fw_status for write/commit errors, else 0 */
    uint8_t window;        /* segments per acknowledged block (TRANSFER_WINDOW) */
} proto_xfer_ack;

typedef struct {
    uint8_t cmd;  /* proto_cmd */
    uint8_t node; /* 0..63: the addressee (->) or the sender (<-) */
    union {
        proto_enable enable;
        proto_set_drive set_drive;
        proto_hb_request hb_request;
        proto_param param; /* GetParam (index), SetParam, ParamValue */
        uint8_t action;    /* ConfigCommand; BootCommand (bits 0-3) */
        uint8_t diag_page; /* DiagRequest: PROTO_DIAG_* (0..15 encodable) */
        proto_diag diag;
        uint8_t info_page; /* InfoRequest: PROTO_INFO_* (0..15 encodable) */
        proto_info info;   /* DeviceInfo */
        proto_heartbeat heartbeat;
        proto_answer answer; /* CommandReject, CommandAck */
        proto_status status;
        proto_sweep_start sweep_start;
        proto_sweep_point sweep_point;
        proto_sweep_result sweep_result;
        proto_xfer_control xfer_control; /* TransferControl */
        proto_xfer_data xfer_data;       /* TransferData */
        proto_xfer_ack xfer_ack;         /* TransferAck */
        proto_setpoint setpoint;         /* SetSpeed, SetAmplitude */
        proto_status_ext status_ext;
        proto_feed_rate feed_rate; /* FeedRateStatus */
        proto_recipe recipe;
        proto_node_assign node_assign; /* NodeAssign */
    } u;
} proto_msg;

/* One message's fields into its frame's data d (8 bytes, zeroed by the
 * caller; only the message's length is written) and back, per message
 * (messages.def's fn): what proto_encode and proto_decode dispatch to, and
 * what a program that speaks a few of the messages (the bootloader) calls
 * alone. proto_enc_*: 0, or -1 if a field does not fit its bits (d then
 * partly written). proto_dec_*: FW_OK, or FW_BAD_VALUE for a reserved bit
 * set or a value the field can not hold (*v then partly filled). Pure;
 * any context. */
#define PROTO_MSG(cmd, name, id, type, member, fn, dlc, to) \
    int proto_enc_##fn(const type *v, uint8_t *d);          \
    fw_status proto_dec_##fn(const uint8_t *d, type *v);
#include "firmware/proto/messages.def"
#undef PROTO_MSG

#endif
