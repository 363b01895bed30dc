/* keep.ld - blocks at fixed addresses that the application and the
 * bootloader share, just below the shared block, NOLOAD and never zeroed
 * by a start-up (QEMU keeps SRAM across a system reset):
 *   0x2001FF40  the emulated watchdog (tick/hal_watchdog.c, qemu_iwdg): the
 *               chip's, not an image's, as the IWDG's registers are; the
 *               bootloader stops it at every reset (a system reset stops the
 *               IWDG) and starts it before it starts an image;
 *   0x2001FF80  the SLCAN adapter's channel state (hal_can.c): the adapter
 *               is the host's side of the serial line and, as a USB-SLCAN
 *               adapter would, stays open while the MCU behind it resets. */
MEMORY
{
    QEMU_KEEP (rw) : ORIGIN = 0x2001FF40, LENGTH = 128
}
SECTIONS
{
    .qemu_iwdg 0x2001FF40 (NOLOAD) :
    {
        KEEP(*(.qemu_iwdg))
    } > QEMU_KEEP
    .slcan_keep 0x2001FF80 (NOLOAD) :
    {
        KEEP(*(.slcan_keep))
    } > QEMU_KEEP
}
ASSERT(ORIGIN(QEMU_KEEP) + LENGTH(QEMU_KEEP) <= __boot_shared, "the kept blocks are below the shared block")
ASSERT(SIZEOF(.qemu_iwdg) <= 64 && SIZEOF(.slcan_keep) <= 64, "64 bytes each")
