/* iwdg_block.c - the emulated IWDG's block (qemu_board.h, qemu_iwdg):
 * the state both the bootloader (stop at reset, start before an image)
 * and the application (tick/hal_watchdog.c: the counting) share, at its
 * fixed address (keep.ld). */
#include <stdint.h>

#include "boards/qemu-netduinoplus2/qemu_board.h"

__attribute__((section(".qemu_iwdg"))) volatile qemu_iwdg_block qemu_iwdg;

void qemu_iwdg_stop(void)
{
    qemu_iwdg.magic = 0;
    qemu_iwdg.clock_hz = 0;
    qemu_iwdg.limit = 0;
    qemu_iwdg.count = 0;
}

void qemu_iwdg_start(uint32_t timeout_ms)
{
    qemu_iwdg.timeout_ms = timeout_ms;
    qemu_iwdg.clock_hz = 0; /* the image's board code starts its clock (qemu_watchdog_resume) */
    qemu_iwdg.limit = 0;
    qemu_iwdg.count = 0;
    qemu_iwdg.magic = QEMU_IWDG_MAGIC;
}
