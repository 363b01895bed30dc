/* twin.h - the register-level twin of the STM32F405: a Cortex-M4 under
 * Unicorn (libunicorn) running the image's bytes, on the chip of
 * twin_mcu.h, in virtual time.
 *
 * The engine (twin.c) gives the CPU what Unicorn leaves out of the M
 * profile (ARMv7-M B1.5): exception entry (the 8-word frame on the stack
 * in use, 8-byte alignment per CCR.STKALIGN, EXC_RETURN in LR, IPSR, the
 * vector from VTOR), exception return (the EXC_RETURN values 0xFFFFFFF1,
 * F9, FD, unstacking), tail-chaining (a pending exception taken at the
 * return without unstacking), preemption by group priority with BASEPRI,
 * PRIMASK and FAULTMASK as the CPU holds them, and the reset (MSP and PC
 * from the vector table at 0, the boot alias of the flash with BOOT0 = 0).
 * Synchronous faults Unicorn reports (undefined instruction, a
 * coprocessor instruction with the FPU off, an invalid state) become
 * UsageFault (or HardFault, FORCED, when it is not enabled) as B1.5.
 * Bus errors, fetches from execute-never regions and a BKPT with no
 * debugger stop the run, or, with twin_set_chip_faults, are the BusFault,
 * MemManage fault and HardFault (DEBUGEVT) the chip takes.
 *
 * Time: each executed basic block advances the core clock by its
 * modelled cycles (stated here, as the README does): 1 per instruction, 1
 * more per load or store, 1 more per register of LDM/STM/PUSH/POP, 6 more
 * for a division, 2 per block for the pipeline refill of the branch that
 * ends it, and on a flash fetch with the ART's instruction cache off
 * (FLASH_ACR.ICEN = 0) the ACR's wait states once per 16-byte line and
 * once for the refill; exception entry 12 cycles, return 10, a
 * tail-chain 6 (Cortex-M4 TRM, zero wait states). Interrupts are taken
 * at block boundaries. While the flash is busy (erase, program) a CPU
 * running from flash stalls until it is done.
 *
 * An access no model knows stops the run with the address and the PC of
 * the instruction (found by decoding the block with Capstone and
 * matching the effective addresses). */
#ifndef TWIN_H
#define TWIN_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "host-sim/twin/twin_mcu.h"

typedef struct twin twin;

/* Called every service_tu of virtual time while the CPU runs (the
 * board's TCP bridge, real-time pacing). */
typedef void (*twin_service_fn)(void *ctx, twin *t);

typedef struct {
    uint64_t blocks, instructions, exceptions, tail_chains, faults;
    uint64_t resets;
    /* the ADC interrupt (the control tick): cycles from the start of its
     * entry to the end of its return (or its tail-chain), per tick */
    uint64_t tick_count;
    uint64_t tick_cycles_sum;
    uint32_t tick_cycles_min, tick_cycles_max;
    uint64_t stall_tu; /* time the CPU stalled on a busy flash */
} twin_stats;

twin *twin_new(const twin_board_ops *board, void *board_ctx, char *err, size_t errlen);
void twin_free(twin *t);
twin_mcu *twin_chip(twin *t);

/* The bytes of an Intel HEX file (records 00, 01, 02, 04, 05) into the
 * flash as OpenOCD's "program" writes them: each sector the file touches
 * is erased first, then the bytes are programmed; the other sectors keep
 * what they held. -1 with the reason (a bad record, a checksum, an
 * address outside the flash) in err. */
int twin_load_hex(twin *t, const char *path, char *err, size_t errlen);

/* Power-on reset (the SRAM's noise, every reset flag of a power-up). */
void twin_power_on(twin *t);
/* The NRST pin pulled low and released. */
void twin_pin_reset(twin *t);

/* Runs until virtual time reaches t_end (0) or the run stops (1: an
 * unmodelled access, a broken rule, a lockup; twin_stop_message). */
int twin_run_until(twin *t, twin_time t_end);
int twin_run_for(twin *t, twin_time d);
twin_time twin_now(const twin *t);
bool twin_stopped(const twin *t);
const char *twin_stop_message(const twin *t);
uint32_t twin_stop_pc(const twin *t);

void twin_set_service(twin *t, twin_service_fn fn, void *ctx, twin_time period);
/* Real-time pacing: virtual time never runs ahead of the wall clock
 * (scaled by factor; 0: off). */
void twin_set_pacing(twin *t, double factor);

const twin_stats *twin_get_stats(const twin *t);
void twin_reset_tick_stats(twin *t);

/* Coverage: the flash halfwords of executed instructions. */
bool twin_executed(const twin *t, uint32_t addr);
/* Writes the executed flash ranges ("0xSTART 0xEND" per line, end
 * exclusive) for the coverage report. 0, or -1. */
int twin_write_coverage(const twin *t, const char *path);

/* The CPU's faults as the silicon takes them, where by default the run
 * stops (nothing unmodelled passes silently, and a BKPT ends a test
 * program): a load from a reserved address is a precise BusFault
 * (PRECISERR, BFAR), a store an imprecise one, a fetch from nothing
 * IBUSERR, a fetch from an execute-never region of the default memory map
 * (0x40000000 up) a MemManage fault (IACCVIOL), a BKPT with no debugger a
 * HardFault (DEBUGEVT); each escalated to HardFault as B1.5 says. */
void twin_set_chip_faults(twin *t, bool on);

/* A test's change to the code (a broken program, for the CPU's fault
 * paths): the bytes written into the flash at addr as they are, past the
 * flash interface, and the code translated from them dropped. 0, or -1
 * outside the main flash. */
int twin_patch_code(twin *t, uint32_t addr, const void *bytes, uint32_t len);

/* A snapshot of the whole twin (twin_snapshot.c): the CPU's registers,
 * the memories and every model's state. Restored into the twin it was
 * taken from (-1 for another), the run goes on exactly as it went on from
 * the moment it was taken; a scenario that starts from a restored snapshot
 * is as independent of the one before as a freshly powered twin. The
 * coverage, the translated code, the service and the log are not part of
 * it. NULL: out of memory. */
typedef struct twin_snapshot twin_snapshot;
twin_snapshot *twin_snapshot_save(twin *t);
int twin_snapshot_restore(twin *t, const twin_snapshot *s);
void twin_snapshot_free(twin_snapshot *s);

/* The CPU's registers (for tests and reports). */
uint32_t twin_reg(twin *t, int uc_reg);

#endif
