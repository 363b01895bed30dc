/* twin_engine.h - the engine's internals, shared by its files and by no
 * one else (the models see twin_mcu.h, the boards and tests twin.h):
 *   twin.c           Unicorn's set-up, the memory map, the reset, the run loop
 *   twin_hooks.c     the hooks Unicorn calls: the peripheral bus and the
 *                    PPB dispatched to the models, flash stores, the block
 *                    hook's time, stalls and interrupts, CPU exceptions
 *   twin_exc.c       ARMv7-M exception entry, return, tail-chaining, faults
 *   twin_decode.c    what Capstone reads in the code: a block's cycles,
 *                    the flash it covers, the instruction behind an access
 *   twin_snapshot.c  the whole twin's state saved and restored
 * See twin.h for what is modelled and how time is counted. */
#ifndef TWIN_ENGINE_H
#define TWIN_ENGINE_H

#include <capstone/capstone.h>
#include <time.h>
#include <unicorn/unicorn.h>

#include "host-sim/twin/twin.h"

#define TWIN_BLOCK_CACHE_BITS 16
#define TWIN_STOP_ADDR        1u /* never a PC: the run's "until" */

/* A translated block's modelled cost (twin_decode.c), cached by address
 * and size; `acr` is the FLASH_ACR its cycles were computed for. */
typedef struct {
    uint32_t addr, size;
    uint32_t n, extra, cycles, acr;
    bool used;
} twin_blk;

/* A store into flash or OTP the CPU made: Unicorn wrote the bytes, the
 * flash interface decides what the cells hold (twin_hooks.c). */
typedef struct {
    uint8_t *cell;
    uint8_t bytes[4];
    unsigned size;
} twin_fixup;

struct twin {
    uc_engine *uc;
    csh cs;
    twin_mcu m;
    twin_blk *cache;
    uint8_t *cover; /* a bit per flash halfword */
    twin_stats st;
    twin_time run_end;
    twin_service_fn service;
    void *service_ctx;
    twin_time service_period, next_service;
    double pacing;
    struct timespec wall0;
    twin_time virt0;
    bool deliverable;
    int best_exc, best_prio;
    uint32_t cur_block, cur_size;
    bool located;
    uint32_t stop_pc;
    twin_fixup fix[16];
    unsigned nfix;
    uint64_t tick_entry;
    bool tick_in;
    /* twin_set_chip_faults: an access where the chip has nothing faults as
     * on the silicon; a data access's fault waits here for the run loop
     * (Unicorn ends the emulation on it) */
    bool chip_faults;
    bool sync_pending;
    int sync_exc;
    uint32_t sync_cfsr, sync_pc, sync_addr;
};

/* ---- twin.c ---- */
void twin_wreg(twin *t, int uc_reg, uint32_t v);
/* QEMU caches the M profile's mode in its TB flags: rebuilt after IPSR or
 * the EPSR changed. */
void twin_rebuild_flags(twin *t);
/* In the flash or its boot alias at 0. */
bool twin_in_flash(uint32_t a);
/* The host bytes behind [a, a + len) of flash, its alias, SRAM, CCM or
 * OTP; NULL elsewhere. */
uint8_t *twin_host_ptr(twin *t, uint32_t a, uint32_t len);
/* Core cycles pass (virtual time with them). */
void twin_spend(twin *t, uint32_t cycles);
/* Translated code of flash offsets [lo, hi) dropped (it changed). */
void twin_drop_code(twin *t, uint32_t lo, uint32_t hi);

/* ---- twin_hooks.c ---- */
uc_err twin_hooks_install(twin *t);
/* The stores into flash made good (before anything can read them). */
void twin_apply_fixups(twin *t);
/* The bus fault a hook recorded, taken (after Unicorn's emulation ended). */
void twin_take_pending_fault(twin *t);

/* ---- twin_exc.c ---- */
/* Exception entry to exc, resuming at return_addr; false: the run stops. */
bool twin_exc_take(twin *t, int exc, uint32_t return_addr);
/* The pending exception that can preempt now, or -1. */
int twin_exc_preempting(twin *t);
/* A synchronous fault (UsageFault, escalated to HardFault or a lockup). */
void twin_exc_fault(twin *t, int exc, uint32_t cfsr_bits, uint32_t pc, const char *what);
/* A BX to EXC_RETURN in Handler mode. */
void twin_exc_return(twin *t);
/* BKPT with no debugger (halting debug and the DebugMonitor off):
 * HardFault with HFSR.DEBUGEVT, at the BKPT (ARMv7-M C1.4). */
void twin_exc_debug_event(twin *t, uint32_t pc);

/* ---- twin_decode.c ---- */
twin_blk *twin_block_of(twin *t, uint32_t addr, uint32_t size);
uint32_t twin_block_cycles(twin *t, twin_blk *b);
/* Appends " [PC 0x...]" to the stop message: the instruction of the
 * current block whose effective address is addr (once per stop). */
void twin_note_stop(twin *t, uint32_t addr);
/* The instruction of the current block whose effective address is addr
 * (the block's start if none matches). */
uint32_t twin_locate(twin *t, uint32_t addr);

#endif
