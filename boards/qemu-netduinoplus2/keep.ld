/* keep.ld - the SLCAN adapter's channel state (hal_can.c), at a fixed
 * address that the application and the bootloader share, just below the
 * shared block: the adapter is the host's side of the serial line and, as
 * a USB-SLCAN adapter would, stays open while the MCU behind it resets
 * (the bootloader starts an image through a reset). NOLOAD, never zeroed
 * by a start-up: QEMU keeps SRAM across a system reset. */
MEMORY
{
    QEMU_KEEP (rw) : ORIGIN = 0x2001FF80, LENGTH = 64
}
SECTIONS
{
    .slcan_keep (NOLOAD) :
    {
        KEEP(*(.slcan_keep))
    } > QEMU_KEEP
}
ASSERT(ORIGIN(QEMU_KEEP) + LENGTH(QEMU_KEEP) <= __boot_shared, "the adapter's state is below the shared block")
