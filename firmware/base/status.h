/* status.h - the firmware's status words: one definition for every module,
 * the bootloader and the host tools, with the values the bus carries
 * (docs/protocol.md), never renumbered:
 *   fw_status   why a request was refused: every module's result and the
 *               CommandReject's Reason (FW_OK: done)
 *   sup_state   the drive's state (the Heartbeat's State)
 *   SUP_FAULT_*, SUP_FLAG_*   the fault and flag bits (the Heartbeat's
 *               Faults): the first ones latch the FAULT state
 * Header only; any context. */
#ifndef FW_STATUS_H
#define FW_STATUS_H

/* Why a request was refused (the CommandReject's Reason). */
typedef enum {
    FW_OK = 0,
    FW_OUT_OF_RANGE = 1,      /* a value outside its limits */
    FW_BAD_LENGTH = 2,        /* frame length wrong for the command */
    FW_WRONG_STATE = 3,       /* not allowed in the present state */
    FW_FAULT_ACTIVE = 4,      /* a latched fault (or its input) is active */
    FW_UNKNOWN_COMMAND = 5,   /* no such command or parameter */
    FW_NEAR_RESONANCE = 6,    /* frequency at or above the guard fraction of the resonance */
    FW_NO_SETPOINT = 7,       /* Enable before any SetDrive */
    FW_READ_ONLY = 8,         /* parameter can not be written */
    FW_STORAGE = 9,           /* saving the configuration failed */
    FW_BAD_VALUE = 10,        /* malformed field (reserved bits set, ...) */
    FW_BAD_DATA = 11,         /* a coefficient set refused: none stored, CRC, version, tick, bounds (coeff_blob.h) */
    FW_NO_SENSOR = 12,        /* needs the accelerometer (sensor_mode 1): the sweep */
    FW_NO_IMAGE = 13,         /* no image to run (Rollback: the other slot is not CONFIRMED) */
    FW_SLOT_READ_ONLY = 14,   /* the update's target slot can not be written on this board */
    FW_NOT_CONFIRMED = 15,    /* an image update while the running image is not confirmed yet */
    FW_SIGNATURE = 16,        /* an image not signed by this board's key (key id, or the signature) */
    FW_SECURITY_COUNTER = 17, /* an image whose security counter is below the board's minimum */
} fw_status;

/* The drive's states (supervisor.h has their meaning). */
typedef enum {
    SUP_IDLE = 0,
    SUP_RAMPING = 1,
    SUP_RUNNING = 2,
    SUP_STOPPING = 3,
    SUP_FAULT = 4,
} sup_state;

/* Fault and warning bits (the Heartbeat's Faults field). The first four
 * and SUP_FAULT_OVERTRAVEL latch the FAULT state; the others are flags. */
#define SUP_FAULT_BREAK       0x0001u /* hardware break (over-current comparator) tripped */
#define SUP_FAULT_OVERCURRENT 0x0002u /* measured bridge current over the limit */
#define SUP_FAULT_BUS_LOW     0x0004u /* DC bus below its minimum */
#define SUP_FAULT_BUS_HIGH    0x0008u /* DC bus above its maximum */
#define SUP_FAULT_OVERTRAVEL  0x0400u /* platform motion past the motion limit's margin (sup_motion_check) */
#define SUP_FAULT_LATCHING    (0x000Fu | SUP_FAULT_OVERTRAVEL)
#define SUP_FLAG_CMD_TIMEOUT  0x0010u /* no valid command within the timeout: ramped down */
#define SUP_FLAG_CAN_BUS_OFF  0x0020u /* the CAN controller went bus-off (and recovered) */
#define SUP_FLAG_CONFIG_RESET 0x0040u /* no valid stored configuration: defaults in use */
#define SUP_FLAG_RESET_FAULT  0x0080u /* the last reset was a watchdog or CPU fault */
#define SUP_FLAG_SENSOR_RANGE 0x0100u /* motion sensor at its ADC rail */
#define SUP_FLAG_MODEL_RANGE  0x0200u /* throw number beyond the speed table */
/* the accelerometer's response is implausible (sensor_check.h): the
 * estimate runs on the model alone until it looks right and is cleared */
#define SUP_FLAG_SENSOR_FAULT 0x0800u
/* running but degraded: a HAL set-up failed (tick, watchdog, CAN), clock
 * fallback, tick overruns (health.h) */
#define SUP_FLAG_DEGRADED     0x1000u
#define SUP_FLAG_MOTION_LIMIT 0x2000u /* the motion limit is capping the drive */
#define SUP_FLAG_BUS_SETTLING 0x4000u /* bus reciprocal not converged yet (drive.h): duties at 50 %, Enable refused */
/* the part may be on a motion other than the table's: the estimate may
 * not be the part's (approach.h) */
#define SUP_FLAG_MULTI_MOTION 0x8000u
/* Notices: bits of the same word that report a condition, not a fault
 * (nothing is wrong with the drive; the tools list them apart): no stored
 * configuration yet, the defaults in use, as on every fresh board. */
#define SUP_NOTICE_MASK       SUP_FLAG_CONFIG_RESET

#endif
