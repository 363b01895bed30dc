/* early.h - placement of start-up code.
 *
 * The linker script keeps flash sectors 1 and 2 free for the configuration
 * slots, so sector 0 (16 KiB) holds only the vector table and the code that
 * runs first or must not depend on anything else: the reset handler, the
 * clock set-up and the fault handlers. STM32F4_EARLY puts a function there;
 * everything else goes to sector 5 onwards. */
#ifndef STM32F4_EARLY_H
#define STM32F4_EARLY_H

#ifdef STM32F4_HOST_TEST
#define STM32F4_EARLY
#else
#define STM32F4_EARLY __attribute__((section(".text.early")))
#endif

#endif
