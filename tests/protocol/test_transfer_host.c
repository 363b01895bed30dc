/* The block transfer's host side (host-sim/feederctl/transfer_host.c)
 * against the firmware on the simulated board, in process: a whole upload;
 * with frames and acks lost on the way (it resends and queries); a node
 * that never answers (no answer, in time); a refusal reported with its
 * reason; the largest transfer (65535 segments) into host-sim's scratch
 * target, and one byte more refused. The firmware's side:
 * test_transfer.c. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "tests/protocol/transfer_sim.h"

/* ---- the host side (transfer_host.c) against the firmware, in process ---- */

typedef struct {
    int drop_data_every; /* drop every n-th TransferData (0: none) */
    int drop_acks;       /* drop the next n TransferAcks */
    int mute;            /* the node never answers */
    int data_frames;
    hal_can_frame pending[64];
    int npending, head;
} sim_link;

static int link_send(void *ctx, const hal_can_frame *f)
{
    sim_link *l = ctx;
    if (proto_id_cmd(f->id) == PROTO_TRANSFER_DATA && l->drop_data_every &&
        ++l->data_frames % l->drop_data_every == 0) {
        return 0; /* lost on the bus */
    }
    if (!l->mute) {
        assert_true(sim_can_inject(f));
    }
    return 0;
}

static int link_recv(void *ctx, hal_can_frame *f, int timeout_ms)
{
    sim_link *l = ctx;
    uint64_t until = sim_ticks() + (uint64_t)timeout_ms * TICK_HZ / 1000;
    for (;;) {
        while (sim_can_collect(f)) {
            if (l->mute) {
                continue;
            }
            if (proto_id_cmd(f->id) == PROTO_TRANSFER_ACK && l->drop_acks > 0) {
                l->drop_acks--;
                continue;
            }
            return 1;
        }
        if (sim_ticks() >= until) {
            return 0;
        }
        sim_run(POLL_EVERY);
    }
}

/* A link whose answers stop (every TransferAck lost) after n sends. */
static sim_link *half_link;
static int sends_before_deaf;
static int deaf_after_send(void *ctx, const hal_can_frame *f)
{
    if (sends_before_deaf-- == 0) {
        half_link->drop_acks = 1000000;
    }
    return link_send(ctx, f);
}

static double link_now(void *ctx)
{
    (void)ctx;
    return sim_time();
}

static int progress_calls;
static uint32_t progress_last;
static void on_progress(void *user, uint32_t done, uint32_t total)
{
    (void)user;
    assert_true(done >= progress_last || done < total);
    assert_true(done <= total);
    progress_last = done;
    progress_calls++;
}

static void test_host_upload(void **state)
{
    (void)state;
    boot();
    const uint32_t len = 5000;
    fill_random(data_a, len, 15);
    sim_link l = {0};
    xfer_io io = {&l, link_send, link_recv, link_now};
    xfer_options o;
    xfer_default_options(&o, TEST_TARGET);
    o.progress = on_progress;
    progress_calls = 0;
    progress_last = 0;
    xfer_result r;
    assert_int_equal(xfer_upload(&io, &o, data_a, len, &r), XFER_OK);
    assert_int_equal(r.crc32, cfg_store_crc32(0, data_a, len));
    assert_int_equal(S.content_len, len);
    assert_memory_equal(S.content, data_a, len);
    assert_int_equal(r.resends, 0);
    assert_int_equal(r.queries, 0);
    assert_int_equal(r.frames_sent, nseg(len));
    assert_int_equal(progress_calls, (int)((nseg(len) + 11) / 12));
    assert_int_equal(progress_last, len);
    printf("host upload in process: %s\n", r.msg);

    /* lossy: every 29th data frame and two acks lost */
    fill_random(data_b, len, 16);
    l = (sim_link){.drop_data_every = 29, .drop_acks = 2};
    assert_int_equal(xfer_upload(&io, &o, data_b, len, &r), XFER_OK);
    assert_memory_equal(S.content, data_b, len);
    assert_true(r.resends > 0);
    assert_true(r.queries >= 1);
    printf("host upload, lossy: %s\n", r.msg);

    /* a refusal: the reason, nothing written */
    int commits = S.commits;
    o.target = 13; /* no sink */
    l = (sim_link){0};
    assert_int_equal(xfer_upload(&io, &o, data_a, len, &r), XFER_REJECTED);
    assert_int_equal(r.reject_reason, FW_OUT_OF_RANGE);
    assert_int_equal(S.commits, commits);

    /* a node that never answers: no answer, within the Begin wait */
    o.target = TEST_TARGET;
    l = (sim_link){.mute = 1};
    double t0 = sim_time();
    assert_int_equal(xfer_upload(&io, &o, data_a, len, &r), XFER_NO_ANSWER);
    assert_true(sim_time() - t0 < (o.max_queries + 2) * o.ack_timeout_ms / 1000.0);
    /* the feeder's answers stop reaching the host mid-way: the host gives
     * up and sends Abort, so the feeder is not left receiving */
    l = (sim_link){0};
    o.max_queries = 2;
    xfer_io half = io;
    half_link = &l;
    half.send = deaf_after_send;
    sends_before_deaf = 40;
    int aborts = S.aborts;
    assert_int_equal(xfer_upload(&half, &o, data_a, len, &r), XFER_NO_ANSWER);
    sim_run(POLL_EVERY * 4);
    assert_int_equal(S.aborts, aborts + 1);
    assert_false(transfer_receiving());
    o.max_queries = 5;
    /* bad arguments: nothing sent */
    assert_int_equal(xfer_upload(&io, &o, data_a, 0, &r), XFER_BAD_ARGS);
}

/* The largest transfer: 65535 segments, the last ack naming segment 65535
 * (the end); one byte more is refused before anything is sent. */
static void test_host_upload_largest(void **state)
{
    (void)state;
    boot();
    transfer_register(TRANSFER_TARGET_SCRATCH, scratch_sink());
    static uint8_t big[TRANSFER_MAX_BYTES + 1];
    fill_random(big, sizeof big, 17);
    sim_link l = {0};
    xfer_io io = {&l, link_send, link_recv, link_now};
    xfer_options o;
    xfer_default_options(&o, TRANSFER_TARGET_SCRATCH);
    xfer_result r;
    assert_int_equal(xfer_upload(&io, &o, big, TRANSFER_MAX_BYTES, &r), XFER_OK);
    uint32_t n;
    const uint8_t *c = scratch_content(&n);
    assert_int_equal(n, TRANSFER_MAX_BYTES);
    assert_memory_equal(c, big, TRANSFER_MAX_BYTES);
    assert_int_equal(r.frames_sent, TRANSFER_MAX_SEGMENTS);
    transfer_status t;
    transfer_get(&t);
    assert_int_equal(t.next_segment, 65535);
    assert_int_equal(xfer_upload(&io, &o, big, TRANSFER_MAX_BYTES + 1, &r), XFER_BAD_ARGS);
    /* and the feeder refuses such a Begin itself */
    proto_msg b = control_msg(PROTO_XFER_BEGIN, TRANSFER_TARGET_SCRATCH, TRANSFER_MAX_BYTES + 1, 0);
    expect_reject(&b, FW_OUT_OF_RANGE);
    transfer_register(TRANSFER_TARGET_SCRATCH, NULL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_host_upload),
        cmocka_unit_test(test_host_upload_largest),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
