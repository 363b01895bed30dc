/* boot_core.h - the bootloader's portable part: the frame
 * handler for its subset of docs/protocol.md, the stay window, the
 * image sink of the block transfer (firmware/proto/transfer.c into
 * update_writer), and the start of a slot. A board's boot main
 * (boards/<board>/boot/boot_main.c) fills a boot_board and calls
 * boot_main; the fuzz harness and the host tests drive boot_init,
 * boot_frame and boot_poll directly.
 *
 * On every reset (boot_main):
 *   1. the shared block (boot_shared.h) holds BOOT_SHARED_JUMP for a slot:
 *      the previous pass decided to run it and reset the chip so that the
 *      image starts from reset state (no peripheral of the bootloader's
 *      left running). The request is consumed (RUN, started_slot), the
 *      slot checked again (boot_image_inspect with the stored minimum
 *      counter: ON_TRIAL or CONFIRMED, header and CRC-32, its vectors
 *      inside the slot and RAM; its signature was verified by the pass
 *      that asked for the jump, a moment before), the watchdog started
 *      (b->watchdog_start: an image that hangs before it starts its own is
 *      still reset, and on trial that reset rejects it), and it is started:
 *      VTOR = slot + 512, MSP = its vector 0, a branch to its vector 1.
 *      Nothing else runs.
 *   2. else: both slots inspected, the minimum security counter raised to
 *      the counter of a CONFIRMED slot above it (boot_counter_floor: its
 *      raise may have been cut off by a power loss), a slot left ON_TRIAL
 *      rejected (the boot decision, hal_image.h); the shared block's STAY
 *      consumed.
 *   3. the CAN set up (the board), a Heartbeat State 5 sent at once and
 *      then every BOOT_HEARTBEAT_MS.
 *   4. something to run and no stay: the window, BOOT_WINDOW_MS listening.
 *      A BootCommand Stay (or a transfer receiving) keeps it in the
 *      bootloader; at the window's end the slot's trial word is programmed
 *      if it is PENDING, the shared block says JUMP and the chip resets
 *      (-> 1.), or, on a board with a quiesce hook, step 1 runs at once.
 *   5. staying: commands until BootCommand Boot (the decision again:
 *      NoImage if nothing runs) or Reset.
 *
 * The commands (node = the board's; broadcast node 0 carried out and
 * answered from the node, except the transfer's: BadValue):
 *   HeartbeatRequest  a Heartbeat if bit 0 (no Status: there is no drive)
 *   InfoRequest       DeviceInfo pages 0-4 (Identity: tick 0, 13 pages, the
 *                     board id, mode 1; the bootloader's version; the board
 *                     name) and 7-12 (the slots); 5, 6, 13+: OutOfRange
 *   TransferControl, TransferData: target 2 only (TRANSFER_TARGET_IMAGE)
 *   BootCommand       1 Reset, 2 Stay, 4 Boot: CommandAck, then the action
 *                     BOOT_ACTION_DELAY_US later (the ack is out); 3
 *                     Rollback: WrongState (the application's); WrongState
 *                     while a transfer receives
 *   the application's other commands: WrongState; unknown: UnknownCommand.
 * A length other than the message's (or a remote frame): BadLength.
 *
 * No heap, no float; BACKGROUND only (there is no tick). */
#ifndef BOOT_CORE_H
#define BOOT_CORE_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal_can.h"
#include "firmware/boot/common/image.h"
#include "firmware/boot/common/sec_counter.h"
#include "firmware/boot/common/update_writer.h"

enum {
    BOOT_WINDOW_MS = 300, /* listening for BootCommand Stay after reset */
    BOOT_HEARTBEAT_MS = 100,
    BOOT_ACTION_DELAY_US = 20000, /* BootCommand's ack is out before the reset */
    BOOT_HB_STATE = 5,            /* Heartbeat.State: the bootloader */
    BOOT_INFO_PAGES = 15,
    BOOT_MAX_FRAMES_PER_POLL = 8,
};

typedef struct {
    uint32_t board_id;      /* HAL_IMAGE_BOARD_* */
    const char *board_name; /* DeviceInfo pages 3-4 */
    const char *version;    /* the bootloader's, pages 1-2 */
    uint32_t slot_addr[HAL_IMAGE_SLOTS];
    uint32_t slot_size[HAL_IMAGE_SLOTS];
    bool writable[HAL_IMAGE_SLOTS];
    const uint8_t *slot_mem[HAL_IMAGE_SLOTS]; /* where the CPU reads them */
    uint32_t ram_start, ram_end;              /* an image's stack pointer must lie in (ram_start, ram_end] */
    const upd_flash *flash;                   /* erase, program, read of a slot */
    /* the key every image must be signed with (the bootloader's key
     * block, 32 bytes); NULL: none, nothing is written or started */
    const uint8_t *pub;
    const sec_counter_flash *counter; /* the minimum security counter's record */
    void (*kick)(void);               /* the watchdog */
    /* just before an image is started (boot_early): the watchdog for it
     * (NULL: none) */
    void (*watchdog_start)(void);
    /* during the window, after each pass, until an interrupt (NULL:
     * none). Under QEMU's -icount sleep=off a waiting CPU lets the virtual
     * clock jump to the next event: the 300 ms window passes in a few wall
     * milliseconds (the application starts at once; a host catches the
     * window by sending BootCommand Stay from before the reset on,
     * tests/qemu/test_qemu_boot.py, as it would on a real bus). Staying
     * with no transfer, the loop polls: a sleeping bootloader's virtual
     * clock would race ahead of the host, its Heartbeats filling the
     * adapter's queue (feederctl boot-stay then heard no answer). During
     * a transfer it sleeps again, as the application does: each window
     * arrives faster (QEMU hands the serial line's bytes over between
     * sleeps; polling, the CPU's time slices end only at the next timer
     * event) and the transfer's 1 s timeout runs from its last accepted
     * frame, as in the application (52 016 bytes into slot B: 34.9 s and
     * 17.9 CPU s of QEMU instead of 50.9 s and 28.4 s) */
    void (*idle)(void);
    void (*reset)(void); /* the chip's reset; does not return on a board */
    /* NULL: an image starts through a reset (step 1 above, from reset
     * state: the real board, whose clock tree the application sets up
     * from reset). Else the image starts at once after this hook has
     * stopped what the bootloader started (its interrupts): QEMU, where a
     * reset moves TIM2's origin and costs the application its exact tick
     * (boards/qemu-netduinoplus2/tick/hal_tick.c). */
    void (*quiesce)(void);
    void (*start)(uint32_t vtor, uint32_t sp, uint32_t pc); /* the jump; does not return on a board */
    volatile void *shared;                                  /* the shared block (boot_shared) */
} boot_board;

/* What the bootloader does next (boot_poll's answer). */
typedef enum {
    BOOT_NEXT_NONE = 0,
    BOOT_NEXT_RUN,   /* run slot (boot_ctx.run_slot): trial, JUMP, reset */
    BOOT_NEXT_RESET, /* BootCommand Reset */
} boot_next;

typedef struct {
    const boot_board *b;
    uint32_t node;        /* 1..63 */
    uint32_t min_counter; /* the stored minimum security counter (raised by decide) */
    hal_image_slot_info info[HAL_IMAGE_SLOTS];
    bool staying;         /* a stay request, a BootCommand Stay, or nothing to run */
    int run_slot;         /* the decision's (-1 none) */
    uint32_t t_start;     /* hal_time_us at boot_init: the window */
    uint32_t t_heartbeat; /* the next heartbeat's */
    bool action_due;      /* a BootCommand's action, at t_action */
    boot_next action;
    uint32_t t_action;
    uint8_t hb_counter;
    uint8_t last_reject;
    upd_writer writer;
    upd_flash wflash; /* the board's flash with this board's header check */
} boot_ctx;

/* BACKGROUND, at reset before anything else: the slot step 1 starts (its
 * request consumed: the block then says RUN and started_slot), with its
 * entry, or -1. */
int boot_early(const boot_board *b, uint32_t *vtor, uint32_t *sp, uint32_t *pc);

/* INIT: steps 2 (inspection, rejects, stay request) for node at now_us.
 * Registers the image sink with the transfer. */
void boot_init(boot_ctx *c, const boot_board *b, uint32_t node, uint32_t now_us);

/* BACKGROUND: one received frame (answers through hal_can_send). */
void boot_frame(boot_ctx *c, const hal_can_frame *f, uint32_t now_us);

/* BACKGROUND: the heartbeat, the transfer's timeout, the window, a
 * BootCommand's action: what to do now. */
boot_next boot_poll(boot_ctx *c, uint32_t now_us);

/* BACKGROUND: BOOT_NEXT_RUN's preparation: the slot's signature verified
 * with the board's key (a slot that fails gets its reject word and the
 * decision is taken again: the other slot, or staying), the trial word of
 * a PENDING slot, the JUMP request. false (and staying) if nothing
 * verifies or the trial word could not be programmed. 44 ms for a 48 KiB
 * image at 168 MHz (firmware/boot/common/image_sig.h). */
bool boot_prepare_run(boot_ctx *c);

/* The board's loop: boot_init, then frames and polls, the resets; never
 * returns on a board (returns after b->reset or b->start if they do). */
void boot_main(const boot_board *b, uint32_t node);

#endif
