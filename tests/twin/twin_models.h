/* twin_models.h - the model tests' fixture: one chip (M) with a board
 * whose pins and analog inputs the tests set, accessed as a CPU would
 * (rd, wr) and through time (run_us); each peripheral group's tests in
 * its own file (models_<group>.c), run by test_twin_models.c. */
#ifndef TWIN_MODELS_H
#define TWIN_MODELS_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "host-sim/twin/twin_mcu.h"

extern twin_mcu M;
extern int ext_pin[9][16]; /* -1 none, else the level the board drives */
extern int analog_value[19];

/* A fresh chip per test (cmocka setup/teardown). */
int twin_models_setup(void **state);
int twin_models_teardown(void **state);
#define T(f) cmocka_unit_test_setup_teardown(f, twin_models_setup, twin_models_teardown)

uint32_t rd(uint32_t a);
void wr(uint32_t a, uint32_t v);
void run_us(double us);
/* The feeder's clock set-up, as clock.c does it (RM0090 7.2). */
void clocks_168(void);

#define RCC     0x40023800u
#define FLASH_R 0x40023C00u
#define IWDG    0x40003000u
#define GPIOA   0x40020000u
#define GPIOB   0x40020400u
#define GPIOC   0x40020800u
#define TIM1    0x40010000u
#define TIM8    0x40010400u
#define TIM2    0x40000000u
#define ADC1    0x40012000u
#define CAN1    0x40006400u

/* The groups (models_<group>.c). */
extern const struct CMUnitTest twin_models_rcc[];
extern const size_t twin_models_rcc_count;
extern const struct CMUnitTest twin_models_flash[];
extern const size_t twin_models_flash_count;
extern const struct CMUnitTest twin_models_iwdg[];
extern const size_t twin_models_iwdg_count;
extern const struct CMUnitTest twin_models_gpio[];
extern const size_t twin_models_gpio_count;
extern const struct CMUnitTest twin_models_tim[];
extern const size_t twin_models_tim_count;
extern const struct CMUnitTest twin_models_adc[];
extern const size_t twin_models_adc_count;
extern const struct CMUnitTest twin_models_can[];
extern const size_t twin_models_can_count;
extern const struct CMUnitTest twin_models_core[];
extern const size_t twin_models_core_count;

#endif
