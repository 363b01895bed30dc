/* cmd_flash.c - the firmware update:
 *
 *   flash FILE [--no-reset]  the image of the update file (update_load.h)
 *                            linked for the node's update target slot, by
 *                            the block transfer to target 2; a progress bar
 *                            on stderr, the time and the throughput; then
 *                            BootCommand Reset (unless --no-reset) and the
 *                            new image's version and slot state once it
 *                            answers
 *   rollback                 BootCommand Rollback: the other CONFIRMED image
 *   boot-stay                BootCommand Stay: reset into the bootloader
 *
 * The file is checked whole before anything is sent (its CRCs, and each
 * image's signature by the key it names: update_load.h); the node's
 * DeviceInfo then says its board and target slot: a file for another
 * board, or without an image for that slot, is refused before the transfer
 * begins, and so is an update while the running image is on trial (the
 * other slot holds the only confirmed image: not-confirmed). Before the
 * first block, which makes the node erase the target, flash says which slot
 * it erases and what that slot holds. The node checks everything again
 * (docs/protocol.md, "Firmware update"). */
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "firmware/proto/transfer.h"
#include "hal/hal_image.h"
#include "host-sim/feederctl/cmd_handlers.h"
#include "host-sim/feederctl/exit_status.h"
#include "host-sim/feederctl/names.h"
#include "host-sim/feederctl/request.h"
#include "host-sim/feederctl/slots.h"
#include "host-sim/feederctl/update_load.h"
#include "host-sim/feederctl/upload.h"
#include "host-sim/feederctl/wire_names.h"

enum {
    WAIT_UP_S = 10,      /* after Reset: the new image answers within */
    WAIT_DOWN_S = 2,     /* an application's answer this soon after the ack and before
                           the node was seen down (silent, or its bootloader) may
                           be the one about to reset */
    WAIT_CONFIRM_S = 20, /* ... and confirms within (0.5 s of its own tick, a command heard:
                            its tick's time, which a loaded host or an emulator stretches
                            far beyond 0.5 s of wall time; a real board takes 0.5 s) */
    BOOT_STAY_S = 3,     /* the bootloader answering this long after its 300 ms window: it stays */
};

static update_file file;

/* ---- the transfer's progress bar ---- */

typedef struct {
    int last_pct;
    int tty;
    double t0;
} bar_state;

static void show_bar(void *user, uint32_t done, uint32_t total)
{
    bar_state *b = user;
    int pct = (int)(100.0 * done / total);
    /* a terminal: the bar redrawn in place; a file or pipe: a line per 10 % */
    if (b->tty ? pct == b->last_pct && done < total : pct / 10 == b->last_pct / 10 && done < total) {
        return;
    }
    b->last_pct = pct;
    char bar[41];
    int fill = pct * 40 / 100;
    for (int i = 0; i < 40; i++) {
        bar[i] = i < fill ? '#' : '.';
    }
    bar[40] = '\0';
    double dt = session_now_s() - b->t0;
    fprintf(stderr, "%sflash: [%s] %3d %% %6.1f of %.1f KiB, %.1f KiB/s%s", b->tty ? "\r" : "", bar, pct, done / 1024.0,
            total / 1024.0, dt > 0 ? done / 1024.0 / dt : 0.0, b->tty && done < total ? "" : "\n");
}

/* ---- waiting for the node after a reset ---- */

static void sleep_s(double t)
{
    struct timespec ts = {.tv_sec = (time_t)t, .tv_nsec = (long)((t - (double)(time_t)t) * 1e9)};
    nanosleep(&ts, NULL);
}

/* An InfoRequest for page 0 answered within 200 ms: the node is up; 1 the
 * application answered, 2 the bootloader (its window after a reset), 0
 * none, -1 the transport failed. */
static int probe(session *s)
{
    proto_msg req = {.cmd = PROTO_INFO_REQUEST, .node = (uint8_t)s->node, .u.info_page = PROTO_INFO_IDENTITY};
    if (session_send(s, &req)) {
        return -1;
    }
    double deadline = session_now_s() + 0.2;
    proto_msg m;
    int r;
    while ((r = session_recv(s, &m, deadline)) == 1) {
        if (m.node == s->node && m.cmd == PROTO_DEVICE_INFO && m.u.info.page == PROTO_INFO_IDENTITY) {
            return m.u.info.p.identity.mode != PROTO_MODE_APPLICATION ? 2 : 1;
        }
    }
    return r < 0 ? -1 : 0;
}

/* req_info, tried again on silence (a lost answer right after a reset, a
 * lossy adapter) until the deadline. */
static int info_retry(session *s, proto_info p[PROTO_INFO_PAGES], double deadline)
{
    int rc;
    while ((rc = req_info(s, p)) == EXIT_NO_ANSWER && session_now_s() < deadline && !session_interrupted()) {
        fc_note("node %u: asking again", s->node);
    }
    return rc;
}

/* After a reset: the node answers again (the application, or the
 * bootloader if it stays), then an application on trial confirms itself;
 * the pages as last read. 0, or the exit status. */
static int wait_up(session *s, proto_info p[PROTO_INFO_PAGES], const char *what)
{
    /* The reset follows the ack within 50 ms of the node's own time, which
     * a busy host or an emulator may stretch beyond any wall-clock guess:
     * an application answering before the node was seen down (no answer,
     * or its bootloader's) counts only WAIT_DOWN_S after the ack. */
    sleep_s(0.1);
    double t0 = session_now_s(), deadline = t0 + WAIT_UP_S, boot_deadline = 0;
    bool down = false;
    int r = 0;
    while (!session_interrupted() && session_now_s() < deadline) {
        r = probe(s);
        if (r < 0 || (r == 1 && (down || session_now_s() > t0 + WAIT_DOWN_S))) {
            break;
        }
        down |= r != 1;
        if (r == 2) {
            if (boot_deadline == 0) {
                boot_deadline = session_now_s() + BOOT_STAY_S;
            } else if (session_now_s() > boot_deadline) {
                break; /* it stays: report it */
            }
        }
        sleep_s(0.1);
    }
    if (r < 0) {
        return session_failed(s);
    }
    if (r == 0) {
        return fc_fail(EXIT_NO_ANSWER, "node %u: %s: no answer within %d s of the reset", s->node, what, WAIT_UP_S);
    }
    int rc = info_retry(s, p, session_now_s() + WAIT_UP_S);
    /* each InfoRequest is a command heard: the confirmation needs one */
    deadline = session_now_s() + WAIT_CONFIRM_S;
    while (rc == 0) {
        int run = slots_running(p);
        if (p[PROTO_INFO_IDENTITY].p.identity.mode != PROTO_MODE_APPLICATION || run < 0 ||
            slots_state(p, (unsigned)run) != HAL_IMAGE_ON_TRIAL || session_now_s() > deadline ||
            session_interrupted()) {
            return 0;
        }
        sleep_s(0.2);
        rc = info_retry(s, p, deadline + WAIT_UP_S);
    }
    return rc;
}

/* What runs now, one line. */
static void report_running(const session *s, const proto_info p[PROTO_INFO_PAGES], const char *what)
{
    char fw[OUT_TEXT_MAX], ver[OUT_TEXT_MAX];
    out_info_text(&p[PROTO_INFO_VERSION_A], &p[PROTO_INFO_VERSION_B], fw);
    if (p[PROTO_INFO_IDENTITY].p.identity.mode != PROTO_MODE_APPLICATION) {
        printf("node %u: %s: the bootloader runs (version %s)\n", s->node, what, fw);
        return;
    }
    int run = slots_running(p);
    if (run < 0) {
        printf("node %u: %s: firmware %s runs, not from a slot\n", s->node, what, fw);
        return;
    }
    slots_version(p, (unsigned)run, ver);
    printf("node %u: %s: firmware %s runs from slot %c (image %s, %s)\n", s->node, what, fw, 'A' + run, ver,
           wire_slot_state(slots_state(p, (unsigned)run)));
}

/* BootCommand action, then what runs once the node is up again. */
static int boot_command(session *s, unsigned action, const char *what)
{
    proto_msg req = {.cmd = PROTO_BOOT_COMMAND, .node = (uint8_t)s->node, .u.action = (uint8_t)action};
    int rc = req_command(s, &req, what);
    if (rc) {
        return rc;
    }
    proto_info p[PROTO_INFO_PAGES] = {0};
    if ((rc = wait_up(s, p, what))) {
        return rc;
    }
    report_running(s, p, what);
    return 0;
}

int boot_check(fc_call *c)
{
    c->req.cmd = PROTO_BOOT_COMMAND;
    c->req.u.action = (uint8_t)c->cmd->code;
    return 0;
}

int boot_run(session *s, fc_call *c)
{
    return boot_command(s, c->req.u.action, c->cmd->name);
}

/* ---- flash ---- */

int flash_check(fc_call *c)
{
    return update_load(c->opt->pos[1], &file); /* a bad file changes nothing on the bus */
}

/* The image to the target slot; 0 or the exit status (printed). */
static int send_image(session *s, const uint8_t *img, uint32_t len, xfer_result *r)
{
    xfer_io io;
    xfer_options o;
    session_xfer_io(s, &io);
    upload_options(s, TRANSFER_TARGET_IMAGE, len, &o);
    /* the first block erases the slot: a 128 KiB sector takes up to 2 s,
     * with the node's main loop (and its acks) stopped meanwhile */
    o.max_queries = 25 + s->timeout_ms / 200;
    bar_state b = {.last_pct = -10, .tty = isatty(2), .t0 = session_now_s()};
    o.progress = show_bar;
    o.progress_user = &b;
    xfer_status st = xfer_upload(&io, &o, img, len, r);
    if (st == XFER_OK) {
        return 0;
    }
    if (session_interrupted()) {
        /* Ctrl-C: abort, and hear the feeder's ack of it before the port
         * closes (the Abort queues behind the window already sent; a port
         * closed at once may lose it, and the feeder would wait for its
         * timeout, refusing a new flash meanwhile) */
        session_clear_interrupt();
        proto_msg ab = {.cmd = PROTO_TRANSFER_CONTROL, .node = (uint8_t)s->node};
        ab.u.xfer_control.op = PROTO_XFER_ABORT;
        bool acked = false;
        if (session_send(s, &ab) == 0) {
            double deadline = session_deadline(s);
            proto_msg m;
            while (!acked && session_recv(s, &m, deadline) == 1) {
                acked = m.node == s->node && m.cmd == PROTO_TRANSFER_ACK && m.u.xfer_ack.state != TRANSFER_RECEIVING;
            }
        }
        return fc_fail(EXIT_NO_ANSWER, "node %u: flash interrupted (Abort sent%s)", s->node,
                       acked ? ", acknowledged" : ", not acknowledged");
    }
    if (st == XFER_TRANSPORT) {
        return session_failed(s);
    }
    printf("node %u: flash: %s\n", s->node, r->msg);
    return st == XFER_NO_ANSWER ? EXIT_NO_ANSWER : EXIT_REJECTED;
}

/* The image of the file for the node's target slot: its index, or -1
 * (the refusal printed). */
static int pick_image(session *s, const char *path, const proto_info p[PROTO_INFO_PAGES], int *target)
{
    uint32_t board = p[PROTO_INFO_IDENTITY].p.identity.board_id;
    if (board != file.board_id) {
        printf("node %u: flash: rejected: '%s' is for board %s (%lu), the node is %s (%lu)\n", s->node, path,
               wire_board(file.board_id), (unsigned long)file.board_id, wire_board(board), (unsigned long)board);
        return -1;
    }
    int t = slots_target(p), run = slots_running(p);
    if (t < 0 && run >= 0 && slots_state(p, (unsigned)run) == HAL_IMAGE_ON_TRIAL) {
        char ver[OUT_TEXT_MAX];
        slots_version(p, (unsigned)run, ver);
        printf("node %u: flash: rejected: %s (the running image, %s in slot %c, is on trial: the other slot holds "
               "the only confirmed image; it is updated once this one confirmed)\n",
               s->node, name_reject(FW_NOT_CONFIRMED), ver, 'A' + run);
        return -1;
    }
    if (t < 0) {
        printf("node %u: flash: rejected: %s (no writable slot to update; 'boot-stay' to update from the "
               "bootloader)\n",
               s->node, name_reject(FW_SLOT_READ_ONLY));
        return -1;
    }
    int k = update_image_for(&file, (unsigned)t);
    if (k < 0) {
        printf("node %u: flash: rejected: '%s' has no image linked for slot %c, the update target\n", s->node, path,
               'A' + t);
        return -1;
    }
    *target = t;
    /* the node's key and counter (DeviceInfo KEY, SECURITY): what it will
     * refuse is refused here, before a byte is sent */
    uint8_t id[HAL_IMAGE_KEY_ID_BYTES];
    uint32_t min = 0;
    int key = slots_key(p, id, &min);
    char fhex[2 * HAL_IMAGE_KEY_ID_BYTES + 1];
    slots_key_hex(file.img[k].key_id, fhex);
    if (key == 0) {
        printf("node %u: flash: rejected: %s (the node has no signing key: it refuses every update)\n", s->node,
               name_reject(FW_SIGNATURE));
        return -1;
    }
    if (key > 0 && memcmp(id, file.img[k].key_id, sizeof id) != 0) {
        char nhex[2 * HAL_IMAGE_KEY_ID_BYTES + 1];
        slots_key_hex(id, nhex);
        printf("node %u: flash: rejected: %s: '%s' (image %s) is signed by another key (file %s, node %s)\n", s->node,
               name_reject(FW_SIGNATURE), path, file.img[k].version, fhex, nhex);
        return -1;
    }
    if (key > 0 && file.img[k].security_counter < min) {
        printf("node %u: flash: rejected: %s: '%s' (image %s): security counter %lu below the node's %lu\n", s->node,
               name_reject(FW_SECURITY_COUNTER), path, file.img[k].version, (unsigned long)file.img[k].security_counter,
               (unsigned long)min);
        return -1;
    }
    return k;
}

int flash_run(session *s, fc_call *c)
{
    const char *path = c->opt->pos[1];
    proto_info p[PROTO_INFO_PAGES] = {0};
    int rc = req_info(s, p), t = -1;
    if (rc) {
        return rc;
    }
    int k = pick_image(s, path, p, &t);
    if (k < 0) {
        return EXIT_REJECTED;
    }
    const uint8_t *img = file.data + file.img[k].offset;
    uint32_t len = file.img[k].length;
    /* said before the first block, which erases the target */
    unsigned tst = slots_state(p, (unsigned)t);
    if (tst == HAL_IMAGE_EMPTY) {
        printf("node %u: flash: erasing slot %c (empty) to write %s\n", s->node, 'A' + t, file.img[k].version);
    } else {
        char ver[OUT_TEXT_MAX];
        slots_version(p, (unsigned)t, ver);
        printf("node %u: flash: erasing slot %c (image %s, %s) to write %s\n", s->node, 'A' + t, ver,
               wire_slot_state(tst), file.img[k].version);
    }
    fflush(stdout);
    xfer_result r;
    if ((rc = send_image(s, img, len, &r))) {
        return rc;
    }
    printf("node %u: flash: %lu bytes into slot %c in %.2f s (%.0f bytes/s), %lu frames, %lu resent\n", s->node,
           (unsigned long)len, 'A' + t, r.seconds, r.seconds > 0 ? len / r.seconds : 0.0, (unsigned long)r.frames_sent,
           (unsigned long)r.resends);
    if (opt_given(c->opt, OPT_NO_RESET)) {
        printf("node %u: flash: slot %c pending; it starts on trial at the next reset\n", s->node, 'A' + t);
        return 0;
    }
    fflush(stdout);
    /* boot_command prints what runs; did the new image come up? */
    if ((rc = boot_command(s, PROTO_BOOT_RESET, "reset")) || (rc = info_retry(s, p, session_now_s() + WAIT_UP_S))) {
        return rc;
    }
    const proto_info *sp = &p[PROTO_INFO_SLOT_A + t];
    unsigned sst = slots_state(p, (unsigned)t);
    if (slots_running(p) != t || sp->p.slot.body_crc != file.img[k].body_crc) {
        printf("node %u: flash: the new image in slot %c did not start (%s)\n", s->node, 'A' + t, wire_slot_state(sst));
        return EXIT_REJECTED;
    }
    printf("node %u: flash: slot %c %s\n", s->node, 'A' + t,
           sst == HAL_IMAGE_CONFIRMED ? "confirmed" : "on trial, not confirmed yet");
    return 0;
}
