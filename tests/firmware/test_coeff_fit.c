/* test_coeff_fit.c - what an uploaded coefficient set is for (why a feeder
 * is commissioned): host-sim with a heavier platform (x1.4: the first resonance at
 * 283.9 Hz instead of 330 Hz) than the build's parameters, the
 * accelerometer off (the observer on the model alone). 150 V at 250 Hz:
 * with the built-in set the estimated part speed is far off; with the set
 * codegen makes for that feeder, uploaded through the transfer sink and
 * activated (ConfigCommand 3's path), it follows the plant. Prints both. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "firmware/app/coeff_set.h"
#include "firmware/store/coeff_store.h"
#include "firmware/store/config_store.h"
#include "firmware/tick/control.h"
#include "firmware/app/supervisor.h"
#include "host-sim/plant/sim.h"
#include "host-sim/hal/sim_hw.h"
#include "model/codegen.h"
#include "model/params.h"

enum { TICK_HZ = 40000 };

/* chao2007.ini with platform_g x 1.4, into path */
static void heavy_ini(const char *path)
{
    FILE *in = fopen("model/params/chao2007.ini", "r"), *out = fopen(path, "w");
    assert_non_null(in);
    assert_non_null(out);
    char line[512];
    int found = 0;
    while (fgets(line, sizeof line, in)) {
        double g;
        if (sscanf(line, "platform_g = %lf", &g) == 1) {
            fprintf(out, "platform_g = %.6f\n", g * 1.4);
            found = 1;
        } else {
            fputs(line, out);
        }
    }
    fclose(in);
    assert_int_equal(fclose(out), 0);
    assert_true(found);
}

/* 150 V / 250 Hz for 2 s from rest; the last second's figures */
static void run_drive(sim_figures *f)
{
    assert_int_equal(sup_set_drive(1500, 25000, 0), FW_OK);
    assert_int_equal(sup_enable(true), FW_OK);
    sim_run(2 * TICK_HZ);
    sim_figures_over(1.0, f);
    assert_int_equal(sup_enable(false), FW_OK);
    sim_run(TICK_HZ); /* ramped down */
    sup_status st;
    sup_get_status(&st);
    assert_int_equal(st.state, SUP_IDLE);
}

static void test_uploaded_set_fits_the_feeder(void **unused)
{
    (void)unused;
    char ini[] = "/tmp/test_coeff_fit_XXXXXX";
    int fd = mkstemp(ini);
    assert_true(fd >= 0);
    heavy_ini(ini);
    sim_options o;
    sim_default_options(&o);
    o.plant_params = ini; /* the feeder */
    o.sensor = 0;         /* the model alone */
    char err[256];
    assert_int_equal(sim_init(&o, err, sizeof err), 0);

    /* the heavy feeder's set, as feeder-model codegen --blob writes it */
    feeder_params p;
    assert_int_equal(feeder_params_load(ini, &p, err, sizeof err), 0);
    static codegen_coeffs c;
    codegen_options co;
    codegen_default_options(&co);
    co.tick_hz = TICK_HZ;
    assert_int_equal(codegen_compute(&p, &co, &c, NULL, err, sizeof err), 0);
    static uint8_t blob[CG_BLOB_BYTES];
    codegen_blob(&c, 1, 0x280, blob);
    remove(ini);

    sim_figures before, after;
    run_drive(&before);
    const transfer_sink *s = &coeff_store_sink;
    assert_int_equal(s->begin(sizeof blob, cfg_store_crc32(0, blob, sizeof blob)), FW_OK);
    for (uint32_t off = 0; off < CG_BLOB_BYTES; off += 6) {
        uint32_t n = CG_BLOB_BYTES - off < 6 ? CG_BLOB_BYTES - off : 6;
        assert_int_equal(s->write(off, blob + off, n), FW_OK);
    }
    assert_int_equal(s->commit(), FW_OK);
    assert_int_equal(coeff_set_activate(), FW_OK);
    assert_int_equal(control()->c->resonance_cHz, c.resonance_cHz);
    run_drive(&after);

    double e0 = before.est_speed / before.true_speed - 1, e1 = after.est_speed / after.true_speed - 1;
    double a0 = before.obs_amplitude / before.true_amplitude - 1, a1 = after.obs_amplitude / after.true_amplitude - 1;
    printf("  feeder at %.2f Hz, 150 V / 250 Hz, no sensor: true speed %.2f mm/s, amplitude %.2f um\n",
           c.resonance_cHz / 100.0, after.true_speed * 1e3, after.true_amplitude * 1e6);
    printf("  built-in set (330 Hz): estimated speed %.2f mm/s (%+.1f %%), amplitude %+.1f %%\n",
           before.est_speed * 1e3, 100 * e0, 100 * a0);
    printf("  uploaded set (%.2f Hz): estimated speed %.2f mm/s (%+.1f %%), amplitude %+.1f %%\n",
           c.resonance_cHz / 100.0, after.est_speed * 1e3, 100 * e1, 100 * a1);
    assert_true(fabs(e0) > 0.3); /* about -77 % for a 280 Hz feeder without its own set */
    assert_true(fabs(e1) < 0.05);
    assert_true(fabs(a1) < 0.03);
}

int main(void)
{
    setvbuf(stdout, NULL, _IOLBF, 0);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_uploaded_set_fits_the_feeder),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
