/* feeder.ld - the stm32f405-feeder image: the STM32F405xG memory map and
 * the common output sections (boards/stm32f4-common/, on the linker's -L
 * path). */

STACK_SIZE = 4K;     /* main loop + the tick + one CAN interrupt, with margin */
NOINIT_SIZE = 64;    /* the fault record */

INCLUDE stm32f405xg-memory.ld
INCLUDE sections.ld
