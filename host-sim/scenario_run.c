/* scenario_run.c - see scenario_run.h: virtual time and the steps'
 * commands (SetDrive, the closed loops, Enable, parameters, injections,
 * the sweep); the checks are scenario_expect.c's, the machine's lines
 * machine.c's. */
#include "host-sim/scenario_run.h"

#include <math.h>
#include <string.h>
#include <time.h>

#include "firmware/store/config.h"
#include "firmware/tick/control.h"
#include "firmware/app/feed_rate.h"
#include "firmware/app/regulator.h"
#include "firmware/app/supervisor.h"
#include "firmware/app/sweep.h"
#include "host-sim/feederctl/names.h"
#include "host-sim/machine.h"
#include "host-sim/plant/sim.h"
#include "host-sim/run_report.h"
#include "host-sim/scenario_expect.h"

double run_wall_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* --realtime: waits until the wall clock has caught up with virtual time. */
static void pace(const run_ctx *rc)
{
    double ahead = sim_time() - (run_wall_s() - rc->realtime_wall0);
    if (ahead > 0) {
        struct timespec ts = {(time_t)ahead, (long)((ahead - (double)(time_t)ahead) * 1e9)};
        nanosleep(&ts, NULL);
    }
}

static void trace_row(run_ctx *rc)
{
    sim_sample s;
    sim_sample_now(&s);
    sup_status st;
    sup_get_status(&st);
    const plant *pl = sim_plant();
    double z_platform = s.tip_true * pl->sin_a;
    fprintf(rc->trace, "%.7f,%s,%.4f,%.4f,%.4f,%.3f,%.5f,%.5f,%.4f,%.4f,%.6f,%.4f,%.4f,%s,%d,%.5f,%.5f,%.4f\n", s.t,
            name_state(st.state), s.v_cmd, s.v_beam[0], s.v_beam[1], s.bus_V, s.tip_true * 1e6, s.tip_obs * 1e6,
            s.accel_true, s.accel_meas, s.x_true * 1e3, s.speed_est * 1e3, s.gamma_est,
            s.stage_true == PART_STICK ? "stick" : "flight", s.stage_est, z_platform * 1e6,
            (z_platform + pl->part.gap) * 1e6, st.distance_um * 1e-3);
}

/* Runs until virtual time t (s), tracing and watching the distance. */
static void run_to(run_ctx *rc, double t, double until_m, int progress, double *reached_at)
{
    uint64_t target = (uint64_t)llround(t * control()->c->tick_hz);
    double next_progress = floor(sim_time() * 2 + 1) / 2;
    while (sim_ticks() < target) {
        uint64_t chunk = rc->trace ? rc->trace_every : 40;
        if (sim_ticks() + chunk > target) {
            chunk = target - sim_ticks();
        }
        sim_run(chunk);
        if (rc->realtime_wall0 > 0) {
            pace(rc);
        }
        if (rc->trace) {
            trace_row(rc);
        }
        if (until_m > 0 && *reached_at < 0 && plant_part_x(sim_plant()) >= until_m) {
            *reached_at = sim_time();
            return;
        }
        if (progress && sim_time() >= next_progress) {
            sim_sample s;
            sim_sample_now(&s);
            sup_status st;
            sup_get_status(&st);
            fprintf(stderr, "  t = %6.2f s  %-8s %6.1f V %7.2f Hz  part at %6.2f mm  speed est %6.2f mm/s\n", s.t,
                    name_state(st.state), st.voltage_dV / 10.0, st.freq_cHz / 100.0, s.x_true * 1e3, s.speed_est * 1e3);
            next_progress += 0.5;
        }
    }
}

/* ---- the identification sweep ---- */

/* sweep [F0 F1 STEP DWELL_MS VOLTS]: 0 or omitted = the default. */
static void sweep_step(run_ctx *rc, const scn_step *st)
{
    double a[5] = {0};
    for (int k = 0; k < st->nargs && k < 5; k++) {
        a[k] = st->args[k];
    }
    double dwell4 = a[3] / 4, half_v = a[4] * 2;
    for (int k = 0; k < 5; k++) {
        if (a[k] < 0) {
            rc->last_reject = FW_OUT_OF_RANGE;
            return;
        }
    }
    if (a[0] > 655.35 || a[1] > 655.35 || a[2] > 655.35 || dwell4 > 255 || half_v > 255 ||
        fabs(dwell4 - round(dwell4)) > 1e-9 || fabs(half_v - round(half_v)) > 1e-9) {
        rc->last_reject = FW_OUT_OF_RANGE; /* the frame could not carry it */
        return;
    }
    sweep_request q = {(uint16_t)llround(a[0] * 100), (uint16_t)llround(a[1] * 100), (uint16_t)llround(a[2] * 100),
                       (uint8_t)llround(dwell4), (uint8_t)llround(half_v)};
    rc->last_reject = sweep_start(&q);
}

/* set VOLTS HZ [RAMP_MS] (SetDrive), set-speed, set-amplitude, set-rate:
 * as their frames would carry them; returns the firmware's answer */
static int drive_step(const char *c, const scn_step *st)
{
    double v = st->args[0], f = st->args[1], r = st->nargs > 2 ? st->args[2] : 0;
    if (!strcmp(c, "set")) {
        if (v < 0 || f <= 0 || r < 0) {
            return FW_OUT_OF_RANGE;
        }
        int rj = sup_set_drive((uint32_t)llround(v * 10), (uint32_t)llround(f * 100), (uint32_t)llround(r));
        if (rj == FW_OK) {
            regulator_stop(); /* SetDrive is the open loop (as the protocol's handler) */
        }
        return rj;
    }
    if (!strcmp(c, "set-rate")) {
        /* as the SetFeedRate frame (0.01 parts/min) */
        if (v <= 0 || v > 600 || f <= 0 || f > 655.35 || r < 0 || r > 60000) {
            return FW_OUT_OF_RANGE;
        }
        return feed_rate_set((uint32_t)llround(v * 100), (uint32_t)llround(f * 100), (uint32_t)llround(r));
    }
    /* as the SetSpeed / SetAmplitude frames (0.01 units) */
    if (v <= 0 || v > 655.35 || f <= 0 || f > 655.35 || r < 0 || r > 60000) {
        return FW_OUT_OF_RANGE;
    }
    if (!strcmp(c, "set-speed")) {
        return regulator_set_speed((uint32_t)llround(v * 100), (uint32_t)llround(f * 100), (uint32_t)llround(r));
    }
    return regulator_set_amplitude((uint32_t)llround(v * 100), (uint32_t)llround(f * 100), (uint32_t)llround(r));
}

/* inject break|overcurrent|sensor|stiffness|bus-sag: 0, or -1 for a bad
 * step (a line on stderr) */
static int inject_step(const run_ctx *rc, const scn_step *st)
{
    if (!strcmp(st->what, "break")) {
        sim_set_break(!strcmp(st->word, "on"));
    } else if (!strcmp(st->what, "overcurrent")) {
        sim_set_overcurrent(st->args[0]);
    } else if (!strcmp(st->what, "sensor")) {
        if (sim_inject_sensor(st->word, st->nargs, st->args)) {
            return fprintf(stderr, "%s:%d: inject sensor: unknown kind '%s' or wrong arguments\n", rc->scn_path,
                           st->line, st->word),
                   -1;
        }
    } else if (!strcmp(st->what, "stiffness")) {
        if (sim_set_stiffness(st->args[0])) {
            return fprintf(stderr, "%s:%d: inject stiffness: %g is outside (0.25, 4)\n", rc->scn_path, st->line,
                           st->args[0]),
                   -1;
        }
    } else {
        sim_set_bus_sag(st->args[0]);
    }
    return 0;
}

/* One step: 0, or -1 for a bad one (a line on stderr). */
static int do_step(run_ctx *rc, const scn_step *st)
{
    int m = machine_step(st, rc->scn_path, &rc->failures); /* the inputs, gates, outputs, track */
    if (m) {
        return m < 0 ? -1 : 0;
    }
    const char *c = st->cmd;
    if (!strcmp(c, "set") || !strcmp(c, "set-speed") || !strcmp(c, "set-amplitude") || !strcmp(c, "set-rate")) {
        rc->last_reject = drive_step(c, st);
    } else if (!strcmp(c, "start")) {
        rc->last_reject = sup_enable(true);
    } else if (!strcmp(c, "stop")) {
        rc->last_reject = sup_enable(false);
    } else if (!strcmp(c, "clear")) {
        rc->last_reject = sup_clear_faults();
    } else if (!strcmp(c, "save")) {
        rc->last_reject = cfg_save();
    } else if (!strcmp(c, "param")) {
        rc->last_reject = FW_UNKNOWN_COMMAND;
        for (uint32_t i = 0; cfg_describe(i); i++) {
            if (!strcmp(cfg_describe(i)->name, st->what)) {
                rc->last_reject = cfg_set(i, (int32_t)llround(st->args[0]));
            }
        }
    } else if (!strcmp(c, "inject")) {
        return inject_step(rc, st);
    } else if (!strcmp(c, "sweep")) {
        sweep_step(rc, st);
    } else if (!strcmp(c, "expect")) {
        return scenario_expect(st, rc->scn_path, rc->last_reject, &rc->failures);
    }
    return 0;
}

void run_trace_header(FILE *trace)
{
    fprintf(trace, "t_s,state,v_cmd_V,v_beam0_V,v_beam1_V,vbus_V,tip_true_um,tip_obs_um,accel_true_m_s2,"
                   "accel_meas_m_s2,part_x_mm,speed_est_mm_s,gamma_est,stage_true,stage_est,platform_z_um,"
                   "part_z_um,distance_est_mm\n");
}

int scenario_run(run_ctx *rc, const scenario *sc, double seconds, double *reached)
{
    *reached = -1;
    for (int i = 0; i < sc->n && *reached < 0; i++) {
        if (sc->s[i].t > seconds) {
            break;
        }
        run_to(rc, sc->s[i].t, rc->until_m, rc->progress, reached);
        if (*reached >= 0) {
            break;
        }
        if (!strcmp(sc->s[i].cmd, "end")) {
            break;
        }
        if (do_step(rc, &sc->s[i])) {
            return 2;
        }
        /* from the command line (no scenario to expect it), a refused
         * SetDrive or Enable is the user's error: say so and stop */
        if (rc->command_line && rc->last_reject != FW_OK) {
            char msg[200];
            snprintf(msg, sizeof msg,
                     "the firmware refused %s: %s (vmax_dV %ld, fmin_cHz %ld, fmax_cHz %ld, "
                     "resonance guard %ld permille of %.2f Hz)",
                     i == 0 ? "SetDrive" : "Enable", name_reject((unsigned)rc->last_reject), (long)cfg_get(CFG_VMAX_DV),
                     (long)cfg_get(CFG_FMIN_CHZ), (long)cfg_get(CFG_FMAX_CHZ), (long)cfg_get(CFG_RES_GUARD_PERMILLE),
                     control()->c->resonance_cHz / 100.0);
            return host_sim_fail(msg);
        }
    }
    if (*reached < 0) {
        run_to(rc, seconds, rc->until_m, rc->progress, reached);
    }
    return 0;
}