/* transfer.h - the block transfer's receiving end: a byte stream from the
 * host, in 6-byte segments, acknowledged per window, into a sink chosen by
 * target (the coefficient set, the firmware image, host-sim's scratch).
 *
 * The CAN messages (TransferControl, TransferData, TransferAck) are
 * protocol.c's; this module is the state machine behind them and knows no
 * frame. The exchange (docs/protocol.md, "Block transfer"):
 *
 *   Begin(target, length, crc) -> the sink's begin (may erase: the drive
 *     must be IDLE) -> RECEIVING, next segment 0.
 *   Data(segment, 6 bytes): only the next expected segment is stored; the
 *     bytes collect in a block of TRANSFER_BLOCK_BYTES (one window of
 *     TRANSFER_WINDOW segments) that goes to the sink's write when full and
 *     at the last segment, then acknowledged (TRANSFER_ANSWER_ACK). A gap
 *     (a later segment) or a duplicate (an earlier one) stores nothing and
 *     is answered once with the next expected segment (the host resends
 *     from there); further ones are silent until an in-order segment.
 *   End: all bytes in and the running CRC-32 equal to Begin's -> the sink's
 *     commit -> COMPLETE; else ERROR (truncated, crc, commit) and the
 *     sink's abort: its previous content stays.
 *   Abort: the sink's abort, IDLE. Timeout: no accepted Data frame or
 *     Query for TRANSFER_TIMEOUT_MS while RECEIVING -> ERROR(timeout),
 *     the sink's abort.
 *
 * The sink's write offsets are multiples of TRANSFER_BLOCK_BYTES (so of 4:
 * flash words), each write TRANSFER_BLOCK_BYTES long except the last.
 *
 * Contexts: transfer_register INIT; everything else BACKGROUND (from
 * protocol.c's handler, or the bootloader's). Never in the tick; no
 * allocation; every call is bounded (one block copy, one sink call).
 *
 * Linkable without the application (the bootloader uses it): time is
 * hal_time_us() (the timeout counts from the last accepted frame, Query,
 * or the return of a sink call: an erase inside one is not the host's
 * silence); the sinks and whether they may write now are the image's,
 * registered at init (transfer_register, transfer_set_may_write: the
 * application's says the drive is IDLE; the bootloader registers none, it
 * drives nothing). No pointer upward: transfer.c calls nothing but what it
 * is given. */
#ifndef FW_TRANSFER_H
#define FW_TRANSFER_H

#include <stdbool.h>
#include <stdint.h>

#include "firmware/base/status.h"

typedef struct {
    fw_status (*begin)(uint32_t total_len, uint32_t total_crc32);           /* BACKGROUND; may erase (outputs off) */
    fw_status (*write)(uint32_t offset, const uint8_t *data, uint32_t len); /* in increasing offset order */
    fw_status (*commit)(void); /* all bytes in: verify (CRC, content) and make it the stored one */
    void (*abort)(void);       /* forget a partial transfer; the previous content stays */
} transfer_sink;

enum {
    TRANSFER_TARGET_COEFFS = 1,
    TRANSFER_TARGET_IMAGE = 2,
    TRANSFER_TARGET_SCRATCH = 15, /* host-sim only (a RAM buffer it can print); never in a board image */
    TRANSFER_TARGETS = 16,        /* 0..15: the TransferControl Target field's 4 bits; 0 is no target */
};

enum {
    TRANSFER_SEGMENT_BYTES = 6, /* data bytes per TransferData frame */
    /* Segments per acknowledged window. The host sends a window in one
     * burst: it must fit the smallest receive queue (the STM32 board's
     * 16-frame ring) with room for other commands; at 500 kbit/s a window
     * takes ~3 ms of bus. */
    TRANSFER_WINDOW = 12,
    TRANSFER_BLOCK_BYTES = TRANSFER_WINDOW * TRANSFER_SEGMENT_BYTES, /* 72: a multiple of 4 */
    /* TransferAck's NextSegment (16 bits) must reach the end: 65535 */
    TRANSFER_MAX_SEGMENTS = 65535,
    TRANSFER_MAX_BYTES = TRANSFER_MAX_SEGMENTS * TRANSFER_SEGMENT_BYTES, /* 393210: 384 KiB less 6 bytes */
    TRANSFER_TIMEOUT_MS = 1000, /* no transfer frame for this long while receiving: aborted */
};

typedef enum {
    TRANSFER_IDLE = 0, /* none since reset, or aborted by the host */
    TRANSFER_RECEIVING = 1,
    TRANSFER_COMPLETE = 2, /* committed: the sink holds the new content */
    TRANSFER_ERROR = 3,    /* ended by an error (transfer_status.error); the sink aborted */
} transfer_state;

typedef enum {
    TRANSFER_ERR_NONE = 0,
    TRANSFER_ERR_TIMEOUT = 1,   /* no frame for TRANSFER_TIMEOUT_MS */
    TRANSFER_ERR_CRC = 2,       /* End: the bytes' CRC-32 is not Begin's */
    TRANSFER_ERR_TRUNCATED = 3, /* End before all bytes were received */
    TRANSFER_ERR_ABORTED = 4,   /* the host's Abort (state IDLE) */
    TRANSFER_ERR_WRITE = 5,     /* the sink's write failed (detail: its reason) */
    TRANSFER_ERR_COMMIT = 6,    /* the sink refused the content at commit (detail: its reason) */
    TRANSFER_ERR_DRIVE = 7,     /* the drive left IDLE: nothing more written */
    TRANSFER_ERR_RESET = 8,     /* the protocol restarted mid-transfer */
} transfer_error;

typedef struct {
    transfer_state state;
    uint8_t target;        /* the last Begin's (0: none) */
    uint8_t error;         /* transfer_error */
    uint8_t detail;        /* fw_status from the sink (WRITE, COMMIT), else 0 */
    uint32_t next_segment; /* 0..segments */
    uint32_t length;       /* Begin's total bytes */
    uint32_t segments;     /* ceil(length / 6) */
    uint32_t crc;          /* CRC-32 of the bytes received so far */
} transfer_status;

/* How a command was answered (TransferAck or nothing). */
typedef enum { TRANSFER_SILENT = 0, TRANSFER_ANSWER_ACK = 1 } transfer_answer;

/* INIT: may_write (BACKGROUND: true while the sinks may write; flash is
 * programmed with the outputs off) is asked at Begin, before every block's
 * write and before the commit. NULL (the default): always. Kept by
 * transfer_reset. */
void transfer_set_may_write(bool (*may_write)(void));

/* INIT (before app_init's protocol_init, or host-sim/tests after it):
 * target 1..15 receives into sink (NULL: none). Other targets ignored. */
void transfer_register(uint8_t target, const transfer_sink *sink);

/* INIT (protocol_init): IDLE. A transfer in progress is aborted (the sink's
 * abort). Keeps the registered sinks. */
void transfer_reset(void);

/* BACKGROUND. Begin: OutOfRange (no sink for target, length 0 or above
 * TRANSFER_MAX_BYTES), WrongState (receiving already: Abort first; the
 * drive not IDLE), or the sink's begin's reason; nothing changes then.
 * FW_OK: RECEIVING (answer with a TransferAck). */
fw_status transfer_begin(uint8_t target, uint32_t length, uint32_t crc32);

/* BACKGROUND. One segment. WrongState (not receiving), OutOfRange
 * (segment >= segments), BadValue (the last segment's padding not zero):
 * nothing changes. FW_OK with *answer: ACK after a block was written, a
 * gap or duplicate (once), or an error (write failed, the drive not IDLE:
 * ERROR, sink aborted); SILENT otherwise. */
fw_status transfer_data(uint32_t segment, const uint8_t data[TRANSFER_SEGMENT_BYTES], transfer_answer *answer);

/* BACKGROUND. End: WrongState if not receiving; else FW_OK, the state
 * COMPLETE or ERROR (answer with a TransferAck). */
fw_status transfer_end(void);

/* BACKGROUND. Abort: always FW_OK; a transfer receiving is aborted (the
 * sink's abort, IDLE with TRANSFER_ERR_ABORTED). */
void transfer_abort(void);

/* BACKGROUND. Query: the host is there (while receiving, the timeout
 * starts again). The answer is a TransferAck of transfer_get(). */
void transfer_query(void);

/* BACKGROUND, every main loop pass: true when the transfer timed out just
 * now (ERROR, sink aborted: answer with a TransferAck). */
bool transfer_poll(void);

/* Any (BACKGROUND's own state). Receiving: the drive must stay off. */
bool transfer_receiving(void);
void transfer_get(transfer_status *s);

#endif
