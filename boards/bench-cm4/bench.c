/* bench.c - see bench.h. */
#include "boards/bench-cm4/bench.h"

#include "firmware/app.h"
#include "firmware/app/supervisor.h"

uint32_t bench_setup(uint32_t voltage_dV, uint32_t freq_cHz)
{
    hal_board_init();
    app_init();
    uint32_t r = sup_set_drive(voltage_dV, freq_cHz, 0);
    return r ? r : sup_enable(true);
}

uint32_t bench_set_drive(uint32_t voltage_dV, uint32_t freq_cHz, uint32_t ramp_ms)
{
    return sup_set_drive(voltage_dV, freq_cHz, ramp_ms);
}

void bench_poll(void)
{
    app_poll();
}
