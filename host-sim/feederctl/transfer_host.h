/* transfer_host.h - the host's end of the block transfer (firmware/
 * transfer.h, docs/protocol.md "Block transfer"): sends a byte buffer to one
 * node's target, window by window, with retry.
 *
 *   Begin -> TransferAck(receiving, next 0, window K)
 *   repeat: the next window's segments (up to K, ending at a multiple of
 *     K) -> the feeder's TransferAck says the next segment it expects:
 *     the end of the window (go on), or earlier (a lost frame: resend from
 *     there); no ack within ack_timeout_ms: Query (up to max_queries in a
 *     row, then "no answer")
 *   End -> TransferAck(complete), or (error, reason).
 * A CommandReject for TransferControl/TransferData, or a TransferAck in
 * state error, ends it with the feeder's reason; the overall timeout ends
 * it. Every end but success (and a failed transport) sends an Abort, so
 * the feeder does not wait for its own timeout. The progress callback follows every window.
 *
 * Transport-agnostic (xfer_io): feederctl runs it on a can_port, the tests
 * and the benchmark on host-sim in-process. Host only; not thread-safe per
 * io. Frames are the firmware's codec (protocol.h); the CRC is the
 * firmware's cfg_store_crc32. */
#ifndef SIM_TRANSFER_HOST_H
#define SIM_TRANSFER_HOST_H

#include <stdint.h>

#include "firmware/proto/protocol.h"

typedef struct {
    void *ctx;
    int (*send)(void *ctx, const hal_can_frame *f);           /* 0, or -1: transport failed */
    int (*recv)(void *ctx, hal_can_frame *f, int timeout_ms); /* 1 a frame, 0 none in time, -1 failed */
    double (*now_s)(void *ctx);                               /* a monotonic clock, s */
} xfer_io;

typedef void (*xfer_progress_fn)(void *user, uint32_t bytes_acked, uint32_t total);

typedef struct {
    unsigned node;             /* 1..63 */
    unsigned target;           /* 1..15 (transfer.h TRANSFER_TARGET_*) */
    int ack_timeout_ms;        /* an answer's wait before a Query (default 200) */
    int max_queries;           /* unanswered Queries in a row before giving up (default 5) */
    double timeout_s;          /* the whole transfer (default 120 s) */
    xfer_progress_fn progress; /* NULL: none */
    void *progress_user;
} xfer_options;

typedef enum {
    XFER_OK = 0,
    XFER_REJECTED = 1,  /* CommandReject: reject_cmd, reject_reason */
    XFER_FAILED = 2,    /* TransferAck in state error: error, detail */
    XFER_NO_ANSWER = 3, /* silence through max_queries Queries, or the overall timeout */
    XFER_TRANSPORT = 4, /* io failed */
    XFER_BAD_ARGS = 5,  /* empty or too long a buffer, a node or target out of range */
} xfer_status;

typedef struct {
    xfer_status status;
    unsigned reject_cmd, reject_reason; /* XFER_REJECTED (fw_status) */
    unsigned error, detail;             /* XFER_FAILED (transfer_error, fw_status) */
    uint32_t crc32;                     /* of the data sent */
    uint32_t frames_sent;               /* TransferData frames, resends included */
    uint32_t resends;                   /* segments sent again after a gap */
    uint32_t queries;                   /* Queries after silence */
    double seconds;                     /* Begin to the final ack */
    char msg[200];                      /* one line: what happened */
} xfer_result;

/* Defaults into *o (node 1, the given target). */
void xfer_default_options(xfer_options *o, unsigned target);

/* Sends data[0..len) to o->node's target o->target. Returns r->status. */
xfer_status xfer_upload(const xfer_io *io, const xfer_options *o, const uint8_t *data, uint32_t len, xfer_result *r);

/* The names of a transfer_error (TransferAck.Error), or "?". */
const char *xfer_error_name(unsigned error);

#endif
