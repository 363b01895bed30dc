/* assert.h - the firmware's preconditions, checked.
 *
 *   FW_ASSERT(c)          c must hold: a caller's broken promise (a NULL
 *                         pointer, an index out of range, a call in the
 *                         wrong state), never input from outside (the bus,
 *                         the flash, the configuration: those are refused
 *                         with a fw_status and change nothing).
 *   FW_PROVEN(c, why)     c holds by a proof named in why (Frama-C EVA's
 *                         run, tests/analysis/eva-alarms.txt, or a bound
 *                         the code above establishes): compiled to nothing
 *                         (c is type-checked, never evaluated). For the
 *                         tick's hot path, which must not pay for a check.
 *
 * A failed FW_ASSERT calls fw_assert_failed(file, line), which every image
 * provides and which does not return:
 *   host-sim and the host tests (host-sim/hal): print the file and line on
 *     stderr and abort(), so a test or a fuzzer stops at the site;
 *   a board (boards/stm32f4/fault.c, boards/bench-cm4): the power outputs
 *     off at once, the site recorded in the fault record the next boot
 *     reports in Diag (reset cause HardFault, exception HAL_FAULT_ASSERT,
 *     PC the assertion's call site: addr2line -e feeder.elf names file and
 *     line), then the watchdog resets the board (interrupts off, nothing
 *     kicks it); the next boot raises SUP_FLAG_RESET_FAULT.
 * The board images pass no file name (FW_ASSERT_FILE is 0 there: the
 * strings would cost flash; the call site's address names the file). */
#ifndef FW_ASSERT_H
#define FW_ASSERT_H

#ifndef FW_ASSERT_FILE
#define FW_ASSERT_FILE __FILE__
#endif

/* Provided by the image's HAL (see above); never returns. */
__attribute__((noreturn, cold)) void fw_assert_failed(const char *file, unsigned line);

/* An expression (no statement of its own), so it counts once as a branch
 * where a function's complexity is measured. */
#ifdef FW_ASSERT_TRAP
/* The bootloader's form (its sector has no room for a call per site): a
 * permanently undefined instruction, so the fault handler records the site
 * as the faulting PC, cuts the outputs and resets, as fw_assert_failed does. */
#define FW_ASSERT(c) ((c) ? (void)0 : __builtin_trap())
#else
#define FW_ASSERT(c) ((c) ? (void)0 : fw_assert_failed(FW_ASSERT_FILE, __LINE__))
#endif

#define FW_PROVEN(c, why) ((void)sizeof(!(c)))

#endif
