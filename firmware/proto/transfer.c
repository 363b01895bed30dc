/* transfer.c - see transfer.h. */
#include "firmware/proto/transfer.h"

#include "firmware/base/assert.h"
#include "hal/hal_time.h"
#include "firmware/base/crc32.h"
#include "firmware/base/deadline.h"

typedef struct {
    transfer_status st;
    const transfer_sink *sink; /* of the transfer receiving (or the last one) */
    uint32_t expected_crc;     /* Begin's TotalCrc32 */
    uint32_t last_rx;          /* hal_time_us() of the last accepted frame or sink call's end */
    uint32_t fill;             /* bytes in block (0..TRANSFER_BLOCK_BYTES) */
    bool resync_sent;          /* a gap/duplicate was answered: silent until one in order */
    uint8_t block[TRANSFER_BLOCK_BYTES];
} transfer_ctx;

static const transfer_sink *sinks[TRANSFER_TARGETS];
static bool (*may_write)(void);
static transfer_ctx T;

void transfer_set_may_write(bool (*fn)(void))
{
    may_write = fn;
}

void transfer_register(uint8_t target, const transfer_sink *sink)
{
    FW_ASSERT(!sink || (sink->begin && sink->write && sink->commit && sink->abort));
    if (target > 0 && target < TRANSFER_TARGETS) {
        sinks[target] = sink;
    }
}

/* Ends the transfer (the sink forgets a partial content) in state, for e. */
static void finish(transfer_state state, transfer_error e, fw_status detail)
{
    if (T.st.state == TRANSFER_RECEIVING && T.sink) {
        T.sink->abort();
    }
    T.st.state = state;
    T.st.error = (uint8_t)e;
    T.st.detail = (uint8_t)detail;
    T.fill = 0;
}

void transfer_reset(void)
{
    if (T.st.state == TRANSFER_RECEIVING) {
        finish(TRANSFER_IDLE, TRANSFER_ERR_RESET, FW_OK);
    }
    T = (transfer_ctx){0};
}

/* The flash writes block and need the outputs off (hal_nvm.h): the
 * image's may_write says when. */
static bool drive_idle(void)
{
    return !may_write || may_write();
}

/* The host's silence counts from now: after a frame, and after each sink
 * call (an erase inside one takes up to 2 s, which is not silence). */
static void heard(void)
{
    T.last_rx = hal_time_us();
}

fw_status transfer_begin(uint8_t target, uint32_t length, uint32_t crc32)
{
    const transfer_sink *sink = target < TRANSFER_TARGETS ? sinks[target] : 0;
    if (!sink || length == 0 || length > TRANSFER_MAX_BYTES) {
        return FW_OUT_OF_RANGE;
    }
    if (T.st.state == TRANSFER_RECEIVING || !drive_idle()) {
        return FW_WRONG_STATE;
    }
    fw_status r = sink->begin(length, crc32);
    if (r != FW_OK) {
        return r;
    }
    T.sink = sink;
    T.st = (transfer_status){.state = TRANSFER_RECEIVING,
                             .target = target,
                             .length = length,
                             .segments = (length + TRANSFER_SEGMENT_BYTES - 1) / TRANSFER_SEGMENT_BYTES};
    T.expected_crc = crc32;
    T.fill = 0;
    T.resync_sent = false;
    heard(); /* from now: the sink's begin may have erased for a while */
    return FW_OK;
}

/* The block to the sink (at its offset); false if that failed (ERROR). */
static bool flush(void)
{
    if (T.fill == 0) {
        return true;
    }
    if (!drive_idle()) {
        finish(TRANSFER_ERROR, TRANSFER_ERR_DRIVE, FW_WRONG_STATE);
        return false;
    }
    /* next_segment * 6 bytes are in, the block's fill among them */
    uint32_t end = T.st.next_segment * TRANSFER_SEGMENT_BYTES;
    if (end > T.st.length) {
        end = T.st.length;
    }
    fw_status r = T.sink->write(end - T.fill, T.block, T.fill);
    heard();
    if (r != FW_OK) {
        finish(TRANSFER_ERROR, TRANSFER_ERR_WRITE, r);
        return false;
    }
    T.fill = 0;
    return true;
}

fw_status transfer_data(uint32_t segment, const uint8_t data[TRANSFER_SEGMENT_BYTES], transfer_answer *answer)
{
    FW_ASSERT(data != 0 && answer != 0);
    *answer = TRANSFER_SILENT;
    if (T.st.state != TRANSFER_RECEIVING) {
        return FW_WRONG_STATE;
    }
    if (segment >= T.st.segments) {
        return FW_OUT_OF_RANGE;
    }
    uint32_t at = segment * TRANSFER_SEGMENT_BYTES;
    uint32_t n = T.st.length - at < TRANSFER_SEGMENT_BYTES ? T.st.length - at : TRANSFER_SEGMENT_BYTES;
    /* the last segment's padding is zero, so a frame has one meaning */
    for (uint32_t i = n; i < TRANSFER_SEGMENT_BYTES; i++) {
        if (data[i]) {
            return FW_BAD_VALUE;
        }
    }
    heard();
    if (segment != T.st.next_segment) {
        /* a gap (a lost frame) or a duplicate (a lost ack): tell the host
         * where to go on, once; the rest of its window is silent */
        if (!T.resync_sent) {
            T.resync_sent = true;
            *answer = TRANSFER_ANSWER_ACK;
        }
        return FW_OK;
    }
    T.resync_sent = false;
    for (uint32_t i = 0; i < n; i++) {
        T.block[T.fill + i] = data[i];
    }
    T.fill += n;
    T.st.crc = crc32_update(T.st.crc, data, n);
    T.st.next_segment++;
    if (T.st.next_segment % TRANSFER_WINDOW == 0 || T.st.next_segment == T.st.segments) {
        (void)flush(); /* a failure is the ERROR state, acknowledged too */
        *answer = TRANSFER_ANSWER_ACK;
    }
    return FW_OK;
}

fw_status transfer_end(void)
{
    if (T.st.state != TRANSFER_RECEIVING) {
        return FW_WRONG_STATE;
    }
    if (T.st.next_segment < T.st.segments) {
        finish(TRANSFER_ERROR, TRANSFER_ERR_TRUNCATED, FW_OK);
        return FW_OK;
    }
    if (T.st.crc != T.expected_crc) {
        finish(TRANSFER_ERROR, TRANSFER_ERR_CRC, FW_OK);
        return FW_OK;
    }
    if (!drive_idle()) {
        finish(TRANSFER_ERROR, TRANSFER_ERR_DRIVE, FW_WRONG_STATE);
        return FW_OK;
    }
    fw_status r = T.sink->commit();
    heard();
    if (r != FW_OK) {
        finish(TRANSFER_ERROR, TRANSFER_ERR_COMMIT, r);
    } else {
        T.st.state = TRANSFER_COMPLETE; /* no abort: the content is the sink's now */
    }
    return FW_OK;
}

void transfer_abort(void)
{
    if (T.st.state == TRANSFER_RECEIVING) {
        finish(TRANSFER_IDLE, TRANSFER_ERR_ABORTED, FW_OK);
    }
}

void transfer_query(void)
{
    if (T.st.state == TRANSFER_RECEIVING) {
        heard();
    }
}

bool transfer_poll(void)
{
    if (T.st.state != TRANSFER_RECEIVING) {
        return false;
    }
    /* wrap-safe: a frame stamped after this poll began is not late */
    if (!deadline_reached(hal_time_us(), T.last_rx + TRANSFER_TIMEOUT_MS * 1000u)) {
        return false;
    }
    finish(TRANSFER_ERROR, TRANSFER_ERR_TIMEOUT, FW_OK);
    return true;
}

bool transfer_receiving(void)
{
    return T.st.state == TRANSFER_RECEIVING;
}

void transfer_get(transfer_status *s)
{
    *s = T.st;
}
