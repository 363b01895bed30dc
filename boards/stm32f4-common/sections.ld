/* sections.ld - output sections for an STM32F4 image with the memory
 * regions of stm32f405xg-memory.ld. The board's script defines
 * STACK_SIZE and NOINIT_SIZE, then INCLUDEs the memory map and this.
 *
 * RAM, from the bottom:
 *   .stack   STACK_SIZE, growing down towards 0x20000000: an overflow
 *            hits the MPU guard over its lowest 256 bytes and faults
 *            (instead of silently overwriting .data), and the fault handler
 *            starts again on a fresh stack from __stack_top
 *   .noinit  NOINIT_SIZE right above it, at a fixed address for a given
 *            STACK_SIZE (the fault record): never written by the start-up
 *            code, so it survives a reset, and a new firmware version finds
 *            it where the old one left it
 *   .data    initialised from flash by Reset_Handler
 *   .bss     zeroed by Reset_Handler
 * No heap: nothing provides _sbrk, and no C library is linked. */

ENTRY(Reset_Handler)

SECTIONS
{
    .isr_vector :
    {
        KEEP(*(.isr_vector))
    } > FLASH_S0

    .text.early :
    {
        *(.text.early .text.early.*)
    } > FLASH_S0

    .text :
    {
        *(.text .text.*)
        *(.glue_7 .glue_7t .vfp11_veneer .v4_bx)
    } > FLASH

    .rodata :
    {
        . = ALIGN(4);
        *(.rodata .rodata.*)
        . = ALIGN(4);
    } > FLASH

    .ARM.exidx :
    {
        *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    } > FLASH

    .stack (NOLOAD) :
    {
        . = ALIGN(256);            /* the MPU guard region (startup.c, STACK_GUARD) */
        __stack_bottom = .;
        . = . + STACK_SIZE;
        . = ALIGN(8);
        __stack_top = .;
    } > RAM

    .noinit (NOLOAD) :
    {
        . = ALIGN(4);
        __noinit_start = .;
        KEEP(*(.noinit .noinit.*))
        . = __noinit_start + NOINIT_SIZE;
        __noinit_end = .;
    } > RAM

    .data :
    {
        . = ALIGN(4);
        __data_start = .;
        *(.data .data.*)
        . = ALIGN(4);
        __data_end = .;
    } > RAM AT > FLASH
    __data_load = LOADADDR(.data);

    .bss (NOLOAD) :
    {
        . = ALIGN(4);
        __bss_start = .;
        *(.bss .bss.* COMMON)
        . = ALIGN(4);
        __bss_end = .;
    } > RAM

    /DISCARD/ :
    {
        *(.ARM.extab* .gnu.linkonce.armextab.*)
    }
}

ASSERT(__noinit_end - __noinit_start == NOINIT_SIZE, ".noinit larger than NOINIT_SIZE")
ASSERT(__stack_bottom == ORIGIN(RAM), "the stack must be at the bottom of RAM")
