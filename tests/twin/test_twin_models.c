/* test_twin_models: each of the twin's chip models on its own, driven
 * through the chip's bus as a CPU would (twin_mcu_read/write) and through
 * time (twin_mcu_advance): its reset values (RM0090's register maps, the
 * ARMv7-M ARM's for the core) and the sequences the reference manual
 * gives (clock start-up and switch, the flash unlock/erase/program, the
 * IWDG's keys and expiry, a timer's update events, the injected ADC
 * sequence, bxCAN's mode handshakes, filters, FIFOs, error counters and
 * bus-off), and the rules whose violation stops a run. One file per
 * peripheral group (models_<group>.c, on the fixture of twin_models.h);
 * this one runs them all. */
#include "tests/twin/twin_models.h"

int main(void)
{
    static const struct {
        const char *name;
        const struct CMUnitTest *tests;
        const size_t *count;
    } groups[] = {
        {"rcc", twin_models_rcc, &twin_models_rcc_count},    {"flash", twin_models_flash, &twin_models_flash_count},
        {"iwdg", twin_models_iwdg, &twin_models_iwdg_count}, {"gpio", twin_models_gpio, &twin_models_gpio_count},
        {"tim", twin_models_tim, &twin_models_tim_count},    {"adc", twin_models_adc, &twin_models_adc_count},
        {"can", twin_models_can, &twin_models_can_count},    {"core", twin_models_core, &twin_models_core_count},
    };
    int failed = 0;
    for (size_t i = 0; i < sizeof groups / sizeof groups[0]; i++) {
        failed += _cmocka_run_group_tests(groups[i].name, groups[i].tests, *groups[i].count, NULL, NULL);
    }
    return failed;
}
