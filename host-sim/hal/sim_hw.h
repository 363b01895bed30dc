/* sim_hw.h - host-sim's simulated controller board: the state behind its
 * implementation of hal/ (hal_sim.c). sim.c moves it through time.
 *
 * One board per process (the firmware is a singleton too). */
#ifndef SIM_HW_H
#define SIM_HW_H

#include <stdbool.h>
#include <stdint.h>

#include "hal/hal.h"

enum {
    SIM_NVM_SLOT_BYTES = 16384,  /* as the STM32F405's 16 KiB sectors */
    SIM_CSET_SLOT_BYTES = 16384, /* coefficient-set slots (hal_cset_nvm.h), as the board's usable size */
    SIM_CAN_QUEUE = 64,
    /* the two image slots (hal_image.h), as the board's 128 KiB
     * sectors, at nominal addresses (nothing runs from them: an image for
     * host-sim is linked for these only in name) */
    SIM_IMAGE_SLOT_BYTES = 131072,
    SIM_IO_QUEUE = 64,            /* the digital inputs' edge queue (hal_io.h) */
    SIM_SEC_COUNTER_BYTES = 1024, /* the minimum security counter's record (sec_counter.h): 128 raises */
};
#define SIM_IMAGE_ADDR_A 0x10000000u
#define SIM_IMAGE_ADDR_B 0x10020000u

typedef struct {
    hal_can_frame q[SIM_CAN_QUEUE];
    unsigned head, count;
} sim_can_queue;

typedef struct {
    /* tick */
    uint32_t tick_hz;
    hal_tick_fn tick_fn;
    uint64_t ticks; /* tick periods completed: virtual time */
    /* PWM */
    hal_pwm_duty pending; /* written this period, latched at the next tick */
    hal_pwm_duty applied; /* driving this period */
    bool enabled;
    bool break_input; /* the comparator's input (fault injection) */
    bool break_latched;
    /* ADC */
    hal_adc_sample adc;
    hal_adc_scale scales;
    /* NVM; a write or erase cut short after nvm_budget more words (-1: never) */
    uint8_t nvm[HAL_NVM_SLOTS][SIM_NVM_SLOT_BYTES];
    long nvm_budget;
    unsigned nvm_writes, nvm_erases;
    /* coefficient-set slots (hal_cset_nvm.h): the same semantics, and the
     * same budget (nvm_budget) cuts their writes and erases short */
    _Alignas(8) uint8_t cset[HAL_CSET_SLOTS][SIM_CSET_SLOT_BYTES];
    /* CAN: rx holds frames for the firmware, tx frames it sent */
    sim_can_queue rx, tx;
    hal_can_status can;
    uint32_t can_bitrate;
    hal_can_filter can_filters[HAL_CAN_MAX_FILTERS];
    unsigned can_nfilters;
    /* watchdog, interrupts, reset */
    uint32_t wd_timeout_ms;
    uint64_t wd_kick_tick;
    bool wd_started, wd_expired;
    bool wd_fail; /* injection: hal_watchdog_start fails */
    uint32_t irq_depth;
    /* test hook: called where the tick interrupt could run inside
     * BACKGROUND code, i.e. at hal_irq_save() before it masks and at
     * hal_irq_restore() after it unmasks the outermost section (a tick
     * can not run inside a section). NULL: none. */
    void (*irq_hook)(void);
    uint32_t reset_cause;
    uint32_t fault_pc;        /* hal_reset_cause's address for a hard fault */
    uint32_t fault_exception; /* hal_fault_exception (HAL_FAULT_NONE) */
    unsigned reset_requests;
    /* the image slots (flash semantics, the budget above cuts
     * their writes short too), the slot the firmware runs from (-1: not
     * started from a slot), the last hal_image_reset (image_resets counts
     * them; sim.c models the boot after one, sim_image_boot) */
    uint8_t image[HAL_IMAGE_SLOTS][SIM_IMAGE_SLOT_BYTES];
    /* the minimum security counter's record (flash semantics, the same
     * budget), and the board's key (hal_image_boot_key: the build's,
     * boot_key_gen.h, unless a test sets another; boot_key_none: none) */
    uint8_t sec_counter[SIM_SEC_COUNTER_BYTES];
    uint8_t boot_key[HAL_IMAGE_PUBLIC_KEY_BYTES];
    bool boot_key_none;
    int image_running;
    unsigned image_resets;
    bool image_reset_pending;
    hal_boot_request image_reset_req;
    /* the tick's health (injection): the tick interrupt masked (sim.c does
     * not call tick_fn), hal_tick_start failing, overruns counted */
    bool tick_masked, tick_fail;
    bool main_stuck; /* injection: sim.c does not call app_poll */
    uint32_t tick_overruns;
    uint32_t clock_source; /* HAL_CLOCK_* (HAL_CLOCK_FIXED) */
    /* digital I/O (hal_io.h): the inputs' levels as the world drives them
     * (sim_io_input: the track's gates, the scenario's inputs), their raw
     * edges queued as the board's EXTI would, edges dropped at a full
     * queue, the outputs; a chip reset keeps the inputs (the world) and
     * turns the outputs off */
    uint32_t io_in;
    hal_io_edge io_q[SIM_IO_QUEUE];
    unsigned io_head, io_count;
    uint32_t io_lost;
    bool io_lost_pending; /* the next edge queued carries HAL_IO_EDGE_LOST */
    uint32_t io_out;
    unsigned io_out_changes; /* writes that changed an output */
    /* hal_board_uid: this instance's, set by sim.c (kept across resets) */
    uint8_t uid[HAL_UID_BYTES];
} sim_hw;

extern sim_hw g_hw;

/* Resets the board to power-on state (erased flash unless keep_nvm). */
void sim_hw_reset(bool keep_nvm);

/* One more word of flash may be written; false once g_hw.nvm_budget is
 * spent (the power is lost). hal_sim.c, hal_image_sim.c. */
bool sim_hw_spend(void);

/* the bootloader's decision over the image slots, as the board's
 * (firmware/boot/core/boot_core.c): the minimum security counter raised to
 * a CONFIRMED slot's, a slot left ON_TRIAL rejected, the slot to run
 * checked for its signature by the board's key (rejected if it fails, and
 * decided again), a PENDING one given its trial word; returns the slot to
 * run (g_hw.image_running is set to it), or -1 (the bootloader would stay:
 * host-sim has none, the firmware then runs as not started from a slot).
 * stay: the request. */
int sim_image_boot(bool stay);

/* An input's level from t_us on (hal_time_us clock): queues a raw edge
 * if it changed (dropped and counted if the queue is full). */
void sim_io_input(unsigned input, bool level, uint32_t t_us);
/* The build's key (boot_key_gen.h) into g_hw.boot_key (sim_hw_reset at
 * power-on). */
void sim_image_default_key(void);

/* CAN frames between the transports and the firmware. */
bool sim_can_inject(const hal_can_frame *f); /* as received from the bus (filtered) */
bool sim_can_collect(hal_can_frame *f);      /* a frame the firmware sent */

#endif
