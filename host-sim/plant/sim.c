/* sim.c - see sim.h. */
#include "host-sim/plant/sim.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "firmware/app.h"
#include "firmware/store/config.h"
#include "firmware/tick/control.h"
#include "model/codegen.h"
#include "host-sim/plant/coeffs_runtime.h"
#include "host-sim/hal/sim_hw.h"

/* Samples of the measurement history, one per millisecond of virtual time. */
enum { HIST_MS = 2000 };

typedef struct {
    double x_true;       /* part position at the end of the ms */
    double est_integral; /* integral of the estimated speed (m) */
    double ymax_t, ymin_t, ymax_o, ymin_o;
} hist_entry;

static struct {
    sim_options o;
    plant pl;
    fw_coeffs coeffs;
    double h;
    double est_integral;
    hist_entry cur;
    hist_entry hist[HIST_MS];
    uint64_t hist_count; /* entries written */
    uint32_t ticks_per_ms;
    double max_beam_diff;
    double v_beam[2];
    /* the track and its gates' sensors */
    track tr;
    bool track_on;
    double xrel_prev_mm;        /* the part's position relative to the platform at the last tick */
    int gate_mode[TRACK_GATES]; /* GATE_* */
    double gate_chatter_us[TRACK_GATES];
} S;

enum { GATE_OK = 0, GATE_BLOCKED, GATE_CLEAR, GATE_CHATTER };

static const unsigned GATE_INPUT[TRACK_GATES] = {HAL_IO_IN_GATE1, HAL_IO_IN_GATE2};

static uint32_t now_us(void)
{
    return (uint32_t)(g_hw.ticks * 1000000u / (g_hw.tick_hz ? g_hw.tick_hz : S.o.tick_hz));
}

/* What a gate's sensor reports now at time t_us. */
static bool gate_level(unsigned g, uint32_t t_us)
{
    switch (S.gate_mode[g]) {
    case GATE_BLOCKED:
        return true;
    case GATE_CLEAR:
        return false;
    case GATE_CHATTER:
        return ((uint64_t)((double)t_us / (S.gate_chatter_us[g] / 2))) & 1u;
    default:
        return S.track_on && track_gate_blocked(&S.tr, g);
    }
}

/* The track's gate changes, into the HAL's inputs (as the board's EXTI
 * would time them). */
static void on_gate(void *ctx, unsigned g, bool blocked, double t_s)
{
    (void)ctx;
    if (S.gate_mode[g] == GATE_OK) {
        sim_io_input(GATE_INPUT[g], blocked, (uint32_t)(uint64_t)floor(t_s * 1e6));
    }
}

const track *sim_track(void)
{
    return S.track_on ? &S.tr : NULL;
}

int sim_inject_gate(unsigned gate, const char *kind, int nargs, const double *args)
{
    if (gate >= TRACK_GATES) {
        return -1;
    }
    int mode;
    double period_us = 0;
    if (!strcmp(kind, "ok") && nargs == 0) {
        mode = GATE_OK;
    } else if (!strcmp(kind, "blocked") && nargs == 0) {
        mode = GATE_BLOCKED;
    } else if (!strcmp(kind, "clear") && nargs == 0) {
        mode = GATE_CLEAR;
    } else if (!strcmp(kind, "chatter") && nargs == 1 && args[0] >= 0.1 && args[0] <= 10000) {
        mode = GATE_CHATTER;
        period_us = args[0] * 1000;
    } else {
        return -1;
    }
    S.gate_mode[gate] = mode;
    S.gate_chatter_us[gate] = period_us;
    uint32_t t = now_us();
    sim_io_input(GATE_INPUT[gate], gate_level(gate, t), t);
    return 0;
}

void sim_set_input(unsigned input, bool level)
{
    sim_io_input(input, level, now_us());
}

/* This instance's unique id: "HSIM", 0, the instance + 1 (big-endian). */
static void set_uid(uint32_t instance)
{
    static const uint8_t base[8] = {'H', 'S', 'I', 'M', 0, 0, 0, 0};
    memcpy(g_hw.uid, base, sizeof base);
    uint32_t v = instance + 1u;
    for (int i = 0; i < 4; i++) {
        g_hw.uid[8 + i] = (uint8_t)(v >> (24 - 8 * i));
    }
}

void sim_default_options(sim_options *o)
{
    memset(o, 0, sizeof *o);
    o->params = "model/params/chao2007.ini";
    o->plant_params = NULL;
    o->tick_hz = 40000;
    o->sensor = -1;
    plant_default_options(&o->plant);
    o->pwm_counts = 0;
    o->background_every = 8;
}

static void reset_minmax(hist_entry *e)
{
    e->ymax_t = e->ymax_o = -INFINITY;
    e->ymin_t = e->ymin_o = INFINITY;
}

int sim_init(const sim_options *o, char *err, size_t errlen)
{
    memset(&S, 0, sizeof S);
    S.o = *o;
    feeder_params fp, pp;
    if (feeder_params_load(o->params, &fp, err, errlen)) {
        return -1;
    }
    const char *pp_path = o->plant_params ? o->plant_params : o->params;
    if (feeder_params_load(pp_path, &pp, err, errlen)) {
        return -1;
    }
    if (o->tick_hz < HAL_TICK_HZ_MIN || o->tick_hz > HAL_TICK_HZ_MAX || o->tick_hz % 1000) {
        snprintf(err, errlen, "tick rate %u Hz: must be a multiple of 1000 in %d..%d", o->tick_hz, HAL_TICK_HZ_MIN,
                 HAL_TICK_HZ_MAX);
        return -1;
    }
    if (coeffs_for_bands(&fp, o->tick_hz, o->bands, &S.coeffs, err, errlen)) {
        return -1;
    }
    if (plant_init(&S.pl, &pp, o->tick_hz, &o->plant)) {
        snprintf(err, errlen, "%s: the beam model has no solution", pp_path);
        return -1;
    }
    S.h = 1.0 / o->tick_hz;
    S.ticks_per_ms = o->tick_hz / 1000;
    reset_minmax(&S.cur);

    sim_hw_reset(false);
    set_uid(o->instance);
    if (o->track) {
        track_init(&S.tr, o->track);
        S.track_on = true;
        /* the gates as they are at power-on: levels, no edges */
        for (unsigned g = 0; g < TRACK_GATES; g++) {
            if (track_gate_blocked(&S.tr, g)) {
                g_hw.io_in |= 1u << GATE_INPUT[g];
            }
        }
    }
    g_hw.adc.vbus = plant_adc_vbus(&S.pl, g_hw.scales.vbus_uV_per_count);
    g_hw.adc.current = g_hw.scales.current_zero_count;
    g_hw.adc.motion = (uint16_t)o->plant.sensor_offset;
    app_use_coeffs(&S.coeffs);
    app_init();
    if (!g_hw.tick_fn) {
        snprintf(err, errlen, "the firmware did not start its tick");
        return -1;
    }
    if (o->sensor >= 0) {
        cfg_set(CFG_SENSOR_MODE, o->sensor);
    }
    return 0;
}

const plant *sim_plant(void)
{
    return &S.pl;
}

double sim_time(void)
{
    return (double)g_hw.ticks * S.h;
}

uint64_t sim_ticks(void)
{
    return g_hw.ticks;
}

void sim_set_break(bool on)
{
    g_hw.break_input = on;
}

void sim_set_overcurrent(double amps)
{
    S.pl.extra_current_A = amps;
}

void sim_set_bus_sag(double fraction)
{
    S.pl.sag = fraction;
}

int sim_inject_sensor(const char *kind, int nargs, const double *args)
{
    plant_sensor_fault f = S.pl.sensor;
    int want = 0;
    if (!strcmp(kind, "ok")) {
        f = (plant_sensor_fault){.mode = PLANT_SENSOR_OK, .gain = 1, .noise_lsb = -1};
    } else if (!strcmp(kind, "flat")) {
        f.mode = PLANT_SENSOR_FLAT;
    } else if (!strcmp(kind, "stuck")) {
        f.mode = PLANT_SENSOR_STUCK;
    } else if (!strcmp(kind, "rail")) {
        f.mode = PLANT_SENSOR_RAIL;
    } else if (!strcmp(kind, "gain")) {
        want = 1;
        if (nargs == 1) {
            f.gain = args[0];
        }
    } else if (!strcmp(kind, "noise")) {
        want = 1;
        if (nargs == 1 && args[0] < 0) {
            return -1;
        }
        if (nargs == 1) {
            f.noise_lsb = args[0];
        }
    } else if (!strcmp(kind, "offset")) {
        if (nargs < 1 || nargs > 2) {
            return -1;
        }
        want = nargs;
        f.offset_m_s2 = args[0];
        f.drift_m_s2_per_s = nargs > 1 ? args[1] : 0;
        f.t0 = S.pl.t;
    } else {
        return -1;
    }
    if (nargs != want) {
        return -1;
    }
    plant_set_sensor_fault(&S.pl, &f);
    return 0;
}

int sim_set_stiffness(double factor)
{
    return plant_set_stiffness(&S.pl, factor);
}

/* The bridge's output across beam b for the duties applied this period. */
static double bridge_out(int b, double bus)
{
    double a = g_hw.applied.leg_a[b], c = g_hw.applied.leg_b[b];
    if (S.o.pwm_counts) { /* the timer's resolution */
        double n = S.o.pwm_counts;
        a = nearbyint(a * n / 65536) * 65536 / n;
        c = nearbyint(c * n / 65536) * 65536 / n;
    }
    return (a - c) / 65536.0 * bus;
}

/* the chip resets (hal_image_reset): the flash, the coefficient
 * and image slots kept, the boot modelled on the slots (sim_image_boot),
 * the firmware started again (the same binary: host-sim runs no image),
 * the plant as it was. */
static void reboot(void)
{
    bool stay = g_hw.image_reset_req == HAL_BOOT_STAY;
    uint64_t ticks = g_hw.ticks;
    sim_hw_reset(true);
    g_hw.ticks = ticks; /* the feeder's time goes on */
    (void)sim_image_boot(stay);
    g_hw.reset_cause = HAL_RESET_SOFTWARE;
    g_hw.adc.vbus = plant_adc_vbus(&S.pl, g_hw.scales.vbus_uV_per_count);
    g_hw.adc.current = g_hw.scales.current_zero_count;
    g_hw.adc.motion = plant_adc_motion(&S.pl);
    app_use_coeffs(&S.coeffs);
    app_init();
    if (S.o.sensor >= 0) {
        cfg_set(CFG_SENSOR_MODE, S.o.sensor);
    }
}

int sim_use_coeffs(const fw_coeffs *c)
{
    if (!c || c->tick_hz != S.coeffs.tick_hz) {
        return -1;
    }
    S.coeffs = *c;
    g_hw.image_reset_req = HAL_BOOT_STAY;
    reboot();
    return 0;
}

static void one_tick(bool background)
{
    /* update event at t_k: latch the duties, sample */
    g_hw.applied = g_hw.pending;
    g_hw.adc.motion = plant_adc_motion(&S.pl);
    g_hw.adc.vbus = plant_adc_vbus(&S.pl, g_hw.scales.vbus_uV_per_count);
    g_hw.adc.current = plant_adc_current(&S.pl, g_hw.scales.current_uA_per_count, g_hw.scales.current_zero_count);
    /* the over-current comparator acts in hardware, before any software */
    if (g_hw.break_input || fabs(S.pl.extra_current_A) > 5.0) {
        g_hw.break_latched = true;
        g_hw.enabled = false;
    }
    if (!g_hw.tick_masked) {
        g_hw.tick_fn();
    }
    double bus = plant_bus_V(&S.pl);
    double v0 = 0, v1 = 0;
    if (g_hw.enabled) {
        v0 = bridge_out(0, bus);
        v1 = bridge_out(1, bus);
    }
    S.v_beam[0] = v0;
    S.v_beam[1] = v1;
    S.max_beam_diff = fmax(S.max_beam_diff, fabs(v0 - v1));
    plant_advance(&S.pl, v0);
    g_hw.ticks++;
    if (S.track_on) {
        /* the parts move as the simulated part does relative to the
         * platform; the gates, on the machine, see the platform move too */
        double xr = S.pl.part.x_rel * 1e3;
        double pm = (S.pl.cos_a * plant_tip(&S.pl) - S.pl.x0) * 1e3;
        track_step(&S.tr, (double)g_hw.ticks * S.h, xr - S.xrel_prev_mm, pm, on_gate, NULL);
        S.xrel_prev_mm = xr;
    }
    for (unsigned g = 0; g < TRACK_GATES; g++) {
        if (S.gate_mode[g] == GATE_CHATTER) {
            uint32_t t = now_us();
            sim_io_input(GATE_INPUT[g], gate_level(g, t), t);
        }
    }
    if (g_hw.wd_started && (g_hw.ticks - g_hw.wd_kick_tick) * 1000 > (uint64_t)g_hw.wd_timeout_ms * g_hw.tick_hz) {
        /* the MCU resets: every output off with it */
        g_hw.wd_expired = true;
        g_hw.enabled = false;
    }
    if (background && S.o.background_every && !g_hw.main_stuck && g_hw.ticks % S.o.background_every == 0) {
        app_poll();
        if (g_hw.image_reset_pending) {
            reboot(); /* a BootCommand's reset */
        }
    }

    /* measurements */
    control_ctx *ctl = control();
    double y = plant_tip(&S.pl), yo = ctl->obs.y * 0x1p-38;
    S.cur.ymax_t = fmax(S.cur.ymax_t, y);
    S.cur.ymin_t = fmin(S.cur.ymin_t, y);
    S.cur.ymax_o = fmax(S.cur.ymax_o, yo);
    S.cur.ymin_o = fmin(S.cur.ymin_o, yo);
    S.est_integral += ctl->est.speed_q8 / 256.0 * 1e-6 * S.h;
    if (g_hw.ticks % S.ticks_per_ms == 0) {
        S.cur.x_true = plant_part_x(&S.pl);
        S.cur.est_integral = S.est_integral;
        S.hist[S.hist_count % HIST_MS] = S.cur;
        S.hist_count++;
        reset_minmax(&S.cur);
    }
}

void sim_run(uint64_t n)
{
    for (uint64_t i = 0; i < n; i++) {
        one_tick(true);
    }
}

void sim_run_tick_interrupt(void)
{
    one_tick(false);
}

void sim_sample_now(sim_sample *s)
{
    control_ctx *ctl = control();
    s->t = sim_time();
    s->v_cmd = ctl->drive.v_mV * 1e-3;
    s->v_beam[0] = S.v_beam[0];
    s->v_beam[1] = S.v_beam[1];
    s->bus_V = plant_bus_V(&S.pl);
    s->tip_true = plant_tip(&S.pl);
    s->tip_obs = ctl->obs.y * 0x1p-38;
    s->accel_true = plant_accel_before(&S.pl);
    s->accel_meas = (g_hw.adc.motion - S.o.plant.sensor_offset) / S.o.plant.sensor_gain;
    s->x_true = plant_part_x(&S.pl);
    s->speed_est = ctl->est.speed_q8 / 256.0 * 1e-6;
    s->gamma_est = sqrt(fmax(ctl->est.gamma2_q16, 0) / 65536.0);
    s->stage_true = S.pl.part.stage;
    s->stage_est = ctl->est.stage;
    s->outputs_on = g_hw.enabled;
}

void sim_figures_over(double window_s, sim_figures *f)
{
    memset(f, 0, sizeof *f);
    uint64_t want = (uint64_t)llround(window_s * 1000);
    if (want > HIST_MS - 1) {
        want = HIST_MS - 1;
    }
    if (want > S.hist_count) {
        want = S.hist_count;
    }
    f->true_distance = plant_part_x(&S.pl);
    f->max_beam_diff = S.max_beam_diff;
    if (want == 0) {
        return;
    }
    const hist_entry *end = &S.hist[(S.hist_count - 1) % HIST_MS];
    double x0 = 0, i0 = 0;
    if (S.hist_count > want) {
        const hist_entry *b = &S.hist[(S.hist_count - 1 - want) % HIST_MS];
        x0 = b->x_true;
        i0 = b->est_integral;
    }
    double tmax = -INFINITY, tmin = INFINITY, omax = -INFINITY, omin = INFINITY;
    for (uint64_t k = 0; k < want; k++) {
        const hist_entry *e = &S.hist[(S.hist_count - 1 - k) % HIST_MS];
        tmax = fmax(tmax, e->ymax_t);
        tmin = fmin(tmin, e->ymin_t);
        omax = fmax(omax, e->ymax_o);
        omin = fmin(omin, e->ymin_o);
    }
    f->window_s = (double)want / 1000.0;
    f->true_amplitude = (tmax - tmin) / 2;
    f->obs_amplitude = (omax - omin) / 2;
    f->true_speed = (end->x_true - x0) / f->window_s;
    f->est_speed = (end->est_integral - i0) / f->window_s;
}
