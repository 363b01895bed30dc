/* test_twin_feeder: the shipped stm32f405-feeder image (flash-all.hex:
 * the bootloader and slot A, the bytes OpenOCD writes) in the twin, every
 * exchange through the board's own bxCAN driver on the modelled bus, in
 * virtual time:
 *   - boot through the bootloader into slot A: the bootloader's Heartbeat
 *     (State 5) first, then the application's; the clock tree at 168 MHz
 *     from the PLL, VTOR at slot A's vectors, the node's bit rate from
 *     BTR equal to the bus's, Heartbeats every 100 ms from node 1;
 *   - info; 150 V / 250 Hz and start: TIM1's (and TIM8's) compare
 *     registers carry the sine, period after period (amplitude from the
 *     registers within 1 %, no sample off the fitted sine by more than 3
 *     counts: no phase jump, no missed tick); the Status against host-sim
 *     at the same point (amplitude 1 %, speed 2 %); stop; a refused
 *     SetDrive with the state unchanged;
 *   - the current at the ADC's rail for one PWM period: the supervisor
 *     trips (over-current) from that one sample and the comparator's break
 *     latches: the outputs stay off after the current is back, Enable is
 *     refused until ClearFaults;
 *   - the machine's I/O (feeder_io.c): the unique id read from the chip's
 *     UID words; the ready output (on, off at a fault, on after
 *     ClearFaults), edges at PA0 and PC3 queued by the EXTI interrupt with
 *     TIM2's microsecond, drained by the main loop; PA1, PC4, PC5 through
 *     their own EXTI vectors;
 *   - node id 5 and vmax saved through the flash driver, kept over a
 *     BootCommand reset and a power cycle, the bootloader's and the
 *     application's Heartbeats from node 5;
 *   - a coefficient set uploaded (block transfer, target 1) and activated;
 *   - a firmware update (1.0.1) into slot B: the 128 KiB erase under the
 *     stretched watchdog, no frame resent, B on trial then confirmed;
 *     rollback to A;
 *   - the watchdog: the tick stopped (TIM1's trigger no longer reaching
 *     the ADC) and the watchdog starved both reset the board
 *     (IWDGRSTF), which reports it;
 *   - bus-off (every frame the node sends destroyed) recovered by itself
 *     (ABOM) and counted;
 *   - a crystal that never starts, a PLL that never locks; a flash erase
 *     error and stuck cells during a save and an update;
 *   - the same scenario twice from the booted board's snapshot: the same
 *     run to the cycle (every scenario that starts from a booted board
 *     restores that snapshot instead of booting again);
 *   - the CPU's faults at the main loop's instruction, in the application
 *     and in the bootloader: an undefined instruction, a BKPT, an SVC, a
 *     load from a reserved address, a branch into the peripheral space;
 *     each through its fault entry to the record, the reset and, in the
 *     application, Diag's cause, exception and PC;
 *   - the main loop stuck while the drive runs: the tick's 750 ms bound
 *     cuts the outputs, the watchdog resets at 1.5 s;
 *   - a failed FW_ASSERT (fw_assert_failed called), in the application and
 *     in the bootloader: the outputs off, the record, the watchdog's reset.
 * At the end the executed flash of every run is written for the coverage
 * report (TWIN_COVERAGE, default build/host/tests/twin/coverage.txt).
 * The scenarios are in feeder_drive.c, feeder_store.c and feeder_faults.c
 * on the fixture of twin_feeder.h; this file runs them.
 *
 * Inputs: build/stm32f405-feeder/flash-all.hex and build/twin-v101/
 * (make test builds both). */
#include "tests/twin/twin_feeder.h"

#include <stdlib.h>

int main(void)
{
    static const struct {
        const char *name;
        const struct CMUnitTest *tests;
        const size_t *count;
    } groups[] = {
        {"drive", twin_feeder_drive, &twin_feeder_drive_count},
        {"store", twin_feeder_store, &twin_feeder_store_count},
        {"faults", twin_feeder_faults, &twin_feeder_faults_count},
        {"io", twin_feeder_io, &twin_feeder_io_count},
    };
    if (getenv("TWIN_TEST")) {
        cmocka_set_test_filter(getenv("TWIN_TEST")); /* one test by name (a pattern) */
    }
    int failed = 0;
    for (size_t i = 0; i < sizeof groups / sizeof groups[0]; i++) {
        failed += _cmocka_run_group_tests(groups[i].name, groups[i].tests, *groups[i].count, NULL, NULL);
    }
    feeder_finish();
    return failed;
}
