/* qemu.ld - the qemu-netduinoplus2 image: the STM32F405xG memory map and
 * the common output sections (boards/stm32f4-common/, on the linker's -L
 * path), as on the real board. QEMU loads the flash parts as ROM; the two
 * flash configuration sectors stay empty (the slots are RAM, hal_nvm.c). */

STACK_SIZE = 4K;     /* main loop + the tick + the USART interrupt, with margin */
NOINIT_SIZE = 23744; /* the fault record (36 bytes), the RAM slots (4 + 2 x 1 KiB), the coefficient-set slots (2 x 10.5 KiB + 4, 8-aligned) */

INCLUDE stm32f405xg-memory.ld
INCLUDE sections.ld
