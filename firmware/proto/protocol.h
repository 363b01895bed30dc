/* protocol.h - the feeder's CAN protocol: the codec and the frame handler.
 *
 * Classic CAN, 11-bit identifiers id = (node << 5) | cmd: node 1..63 (the
 * configuration's node id, CFG_NODE_ID), node 0 = broadcast (commands
 * only); cmd 0x00..0x0F travel host -> feeder, 0x10..0x1F feeder -> host.
 * Every field is little-endian with a fixed scale; every message has one
 * fixed length. firmware/proto/feeder.dbc describes node 1 and docs/protocol.md
 * every message, field, range and reason.
 *
 *   cmd   message            dir  len  fields (byte offset: width)
 *   0x01  Enable             ->    1   0: Run (bits 0-1: 0 stop, 1 run, 2 keep)
 *                                         ClearFaults (bit 2); bits 3-7 zero
 *   0x02  SetDrive           ->    6   0: Voltage_V u16 0.1 V, 2: Frequency_Hz
 *                                         u16 0.01 Hz, 4: RampTime_ms u16 1 ms
 *   0x03  HeartbeatRequest   ->    1   0: ReplyHeartbeat (bit 0), ReplyStatus
 *                                         (bit 1); bits 2-7 zero
 *   0x04  GetParam           ->    1   0: Index u8
 *   0x05  SetParam           ->    5   0: Index u8, 1: Value i32
 *   0x06  ConfigCommand      ->    1   0: Action u8 (1 save, 2 reset defaults,
 *                                         3 use the stored coefficient set,
 *                                         4 use the built-in set)
 *   0x07  DiagRequest        ->    1   0: Page u8 (bits 0-3: PROTO_DIAG_*; bits
 *                                         4-7 zero)
 *   0x08  SweepStart         ->    8   0: F0_Hz u16 0.01 Hz, 2: F1_Hz u16 0.01 Hz,
 *                                         4: Step_Hz u16 0.01 Hz, 6: Dwell_ms u8
 *                                         4 ms, 7: Voltage_V u8 0.5 V (0: default;
 *                                         sweep.h)
 *   0x09  TransferControl    ->    8   0: Op (bits 0-3: PROTO_XFER_*), Target
 *                                         (bits 4-7; Begin only), 1: TotalLength
 *                                         u24 bytes, 4: TotalCrc32 u32 (Begin
 *                                         only; other ops: bytes 1-7 zero)
 *                                         Read (op 5): Target, 1: FirstSegment
 *                                         u24, 4: Count u8 (1..8), 5..7 zero
 *   0x0A  TransferData       ->    8   0: Segment u16 (6-byte units), 2..7: data
 *   0x0B  InfoRequest        ->    1   0: Page u8 (bits 0-3: PROTO_INFO_*; bits
 *                                         4-7 zero)
 *   0x0E  BootCommand        ->    1   0: Action (bits 0-3: 1 reset, 2 stay in the
 *                                         bootloader, 3 rollback, 4 boot (the
 *                                         bootloader's); bits 4-7: 0, or 0xA
 *                                         the all-nodes form (node 0 only:
 *                                         proto_boot_action)) (update.h)
 *   0x10  Heartbeat          <-    5   0: State bits 0-6 (sup_state; 5: the
 *                                         bootloader), bit 7 TrackFull,
 *                                         1: Faults u16, 3: LastReject u8, 4: Counter u8
 *   0x11  CommandReject      <-    2   0: Command u8 (the cmd), 1: Reason u8
 *   0x12  CommandAck         <-    1   0: Command u8
 *   0x13  Status             <-    8   0: Voltage_V u16 0.1 V, 2: Frequency_Hz
 *                                         u16 0.01 Hz, 4: EstAmplitude_um u16
 *                                         0.01 um, 6: EstSpeed_mm_s i16 0.01 mm/s
 *   0x14  ParamValue         <-    5   0: Index u8, 1: Value i32
 *   0x15  Diag               <-    8   0: Page u8, 1..7: the page's fields
 *                                         (proto_diag; docs/protocol.md)
 *   0x16  SweepPoint         <-    8   0: Frequency_Hz u16 0.01 Hz, 2: Gain u24
 *                                         1e-5 m/s^2/V, 5: Phase_deg i16 0.01 deg,
 *                                         7: Voltage_V u8 0.5 V
 *   0x17  SweepResult        <-    8   0: Status u8, 1: Reason u8, 2: Resonance_Hz
 *                                         u16 0.01 Hz, 4: PeakGain u16 0.001
 *                                         m/s^2/V, 6: Points u8, 7: CrossOffset_Hz
 *                                         i8 0.1 Hz (-128 none)
 *   0x18  TransferAck        <-    8   0: State u8, 1: Target u8, 2: NextSegment
 *                                         u16, 4: Error u8, 5: Detail u8 (a
 *                                         fw_status), 6: Window u8, 7: zero
 *  the closed loop (regulator.h) and the tracked resonance:
 *   0x0C  SetSpeed           ->    6   0: Speed_mm_s u16 0.01 mm/s, 2: Frequency_Hz
 *                                         u16 0.01 Hz, 4: RampTime_ms u16 1 ms
 *   0x0D  SetAmplitude       ->    6   0: Amplitude_um u16 0.01 um, 2: Frequency_Hz
 *                                         u16 0.01 Hz, 4: RampTime_ms u16 1 ms
 *   0x1A  StatusExt          <-    8   0: Mode u8 (0 open loop, 1 speed, 2
 *                                         amplitude), 1: Flags u8 (REG_FLAG_*,
 *                                         bits 4-7 zero), 2: Resonance_Hz u16
 *                                         0.01 Hz, 4: Setpoint u16 (0.01 mm/s or
 *                                         0.01 um), 6: MeasAmplitude_um u16 0.01 um
 *   0x19  DeviceInfo         <-    8   0: Page u8, 1..7: the page's fields
 *                                         (proto_info; docs/protocol.md)
 *   0x1C  ReadData           <-    8   0: Segment u16, 2..7: the target's bytes
 *                                         (TransferControl Read's answer; the
 *                                         last segment zero-padded)
 *  a node id by serial (app/serial_addr.h), to node 0 only:
 *   0x1F  NodeAssign         ->    8   0: Op u8 (1 select, 2 assign), 1..7: the
 *                                         serial's bytes 0..6 (select), or 1..5
 *                                         bytes 7..11, 6: NewNode u8, 7 zero
 *  the recipes (app/recipes.h, store/recipe.h):
 *   0x0F  RecipeCommand      ->    8   0: Op (bits 0-3: PROTO_RECIPE_*), Slot
 *                                         (bits 4-7), 1..7: the op's fields
 *   0x1B  RecipeInfo         <-    8   0: Page (bits 0-3: PROTO_RECIPE_NAME_A..
 *                                         TRACK), Slot (bits 4-7), 1..7 the
 *                                         page's fields (as the ops')
 *
 * The codec (proto_encode, proto_decode and the id helpers) is pure: no
 * state, no I/O, no allocation; any context. The firmware, the bootloader
 * and the host tools (feederctl, the tests) link the same code; the
 * firmware's handler is firmware/app/protocol.h, the node's transmit side
 * firmware/proto/link.h. */
#ifndef FW_PROTOCOL_H
#define FW_PROTOCOL_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_can.h"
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
#define PROTO_MSG(cmd, name, id, type, member, fn, dlc) id = cmd,
#include "firmware/proto/messages.def"
#undef PROTO_MSG
} proto_cmd;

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

/* ---- the codec (pure; any context) ---- */

static inline uint32_t proto_id(unsigned node, unsigned cmd)
{
    return ((uint32_t)node << PROTO_CMD_BITS) | (cmd & PROTO_CMD_MASK);
}
static inline unsigned proto_id_node(uint32_t id)
{
    return (id >> PROTO_CMD_BITS) & 0x3Fu;
}
static inline unsigned proto_id_cmd(uint32_t id)
{
    return id & PROTO_CMD_MASK;
}

/* The frame length of cmd's message, or -1 for an unassigned cmd. */
int proto_dlc(unsigned cmd);

/* The DBC name of cmd's message ("SetDrive", ...), or NULL. */
const char *proto_cmd_name(unsigned cmd);

/* One message's fields into its frame's data d (8 bytes, zeroed by the
 * caller; only the message's length is written) and back, per message
 * (messages.def's fn): what proto_encode and proto_decode dispatch to, and
 * what a program that speaks a few of the messages (the bootloader) calls
 * alone. proto_enc_*: 0, or -1 if a field does not fit its bits (d then
 * partly written). proto_dec_*: FW_OK, or FW_BAD_VALUE for a reserved bit
 * set or a value the field can not hold (*v then partly filled). Pure;
 * any context. */
#define PROTO_MSG(cmd, name, id, type, member, fn, dlc) \
    int proto_enc_##fn(const type *v, uint8_t *d);      \
    fw_status proto_dec_##fn(const uint8_t *d, type *v);
#include "firmware/proto/messages.def"
#undef PROTO_MSG

/* BootCommand's addressing rule, the application's and the bootloader's:
 * the Action of byte (a decoded BootCommand's action), or -1 (BadValue)
 * for a broadcast in the plain form or the all-nodes form addressed to one
 * node. Pure. */
static inline int proto_boot_action(uint8_t byte, bool broadcast)
{
    bool all = (byte & ~(unsigned)PROTO_BOOT_ACTION_MASK) == PROTO_BOOT_ALL_NODES;
    return all == broadcast ? (int)(byte & PROTO_BOOT_ACTION_MASK) : -1;
}

/* A standard data frame of cmd's message (proto_dlc(cmd) bytes of d) for
 * node: the identifier, the length, the data. cmd must be assigned. */
void proto_frame(hal_can_frame *f, unsigned node, unsigned cmd, const uint8_t *d);

/* Fills *f (a standard data frame) from *m. Returns 0, or -1 if m->cmd is
 * unassigned, m->node > 63 or a field does not fit its bits (Enable.run > 2,
 * a flag > 1): the frame is then untouched. */
int proto_encode(const proto_msg *m, hal_can_frame *f);

/* Decodes *f into *m. Returns FW_OK, or the reason the frame is not a
 * message of this protocol (*m then undefined):
 *   FW_UNKNOWN_COMMAND  extended identifier or unassigned cmd
 *   FW_BAD_LENGTH       a remote frame, or a length other than the message's
 *   FW_BAD_VALUE        reserved bits set (Enable, HeartbeatRequest,
 *                            DiagRequest, Diag, TransferControl,
 *                            TransferAck, StatusExt), Run = 3, a Diag page
 *                            that does not exist, a TransferControl Op other
 *                            than 1..4 (or a Target with one other than
 *                            Begin), a TransferAck State above 3, StatusExt
 *                            Mode > 2, BootCommand bits 4-7 other than
 *                            0 or 0xA, DeviceInfo SLOT flags bits 6-7,
 *                            SECURITY flags bits 1-7 or byte 7
 * (A DiagRequest for a page that does not exist decodes: the handler
 * answers it with OutOfRange.)
 * Ranges (voltage, frequency, parameters) are the handler's business. */
fw_status proto_decode(const hal_can_frame *f, proto_msg *m);

/* The messages a node receives: the host's range (cmd < 0x10) and the two
 * host -> feeder messages in the feeder's range (SetFeedRate, NodeAssign). */
#define PROTO_TO_NODE(cmd)                                                                                    \
    ((unsigned)(cmd) < (unsigned)PROTO_TO_FEEDER_LIMIT || (unsigned)(cmd) == (unsigned)PROTO_SET_FEED_RATE || \
     (unsigned)(cmd) == (unsigned)PROTO_NODE_ASSIGN)

/* A node's halves of the codec: proto_encode for the messages a node sends
 * (else -1), proto_decode for the messages it receives (else
 * FW_UNKNOWN_COMMAND). The same coders as proto_encode and proto_decode:
 * the node's image links only the half it uses (about 1.5 KiB less on the
 * Cortex-M4); the host tools use the whole codec. */
int proto_encode_report(const proto_msg *m, hal_can_frame *f);
fw_status proto_decode_command(const hal_can_frame *f, proto_msg *m);

#endif
