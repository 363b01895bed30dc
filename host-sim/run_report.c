/* run_report.c - see run_report.h. */
#include "host-sim/run_report.h"

#include <stdbool.h>
#include <stdio.h>

#include "firmware/tick/control.h"
#include "firmware/app/regulator.h"
#include "firmware/app/supervisor.h"
#include "model/cli/json.h"
#include "host-sim/feederctl/names.h"
#include "host-sim/hal/sim_hw.h"
#include "host-sim/machine.h"
#include "host-sim/plant/sim.h"

int host_sim_fail(const char *msg)
{
    fprintf(stderr, "host-sim: %s\n", msg);
    return 2;
}

void run_report_state(void)
{
    sup_status st;
    sup_get_status(&st);
    char fb[160];
    char nb[64];
    printf("state %s, faults %s, notices %s, drive %.1f V at %.2f Hz\n", name_state(st.state),
           name_faults(st.faults, fb, sizeof fb), name_notices(st.faults, nb, sizeof nb), st.voltage_dV / 10.0,
           st.freq_cHz / 100.0);
}

void run_report_text(double wall_s, double reached, double until_mm)
{
    double run_s = sim_time();
    sim_figures f;
    sim_figures_over(run_s >= 2 ? 1.0 : run_s / 2, &f);
    double ns = wall_s / (double)sim_ticks() * 1e9;
    printf("%.3f s simulated (%llu ticks at %u Hz) in %.3f s wall: %.1f ns per tick, %.0fx real time\n", run_s,
           (unsigned long long)sim_ticks(), control()->c->tick_hz, wall_s, ns, run_s / wall_s);
    run_report_state();
    printf("over the last %.3f s:\n", f.window_s);
    printf("  platform amplitude  true %9.4f um   observer %9.4f um\n", f.true_amplitude * 1e6, f.obs_amplitude * 1e6);
    printf("  part speed          true %9.4f mm/s estimated %9.4f mm/s\n", f.true_speed * 1e3, f.est_speed * 1e3);
    printf("  part distance since start: %.4f mm\n", f.true_distance * 1e3);
    if (reached >= 0) {
        printf("  reached %.3f mm at %.4f s\n", until_mm, reached);
    }
}

void run_report_json(double ns, double reached, int failures)
{
    double run_s = sim_time();
    sim_figures f;
    sim_figures_over(run_s >= 2 ? 1.0 : run_s / 2, &f);
    sup_status st;
    sup_get_status(&st);
    reg_status rg;
    regulator_get(&rg);
    char fb[160];
    json_writer j;
    json_begin(&j, stdout);
    json_int(&j, "ticks", (long)sim_ticks());
    json_int(&j, "tick_hz", (long)control()->c->tick_hz);
    json_num(&j, "seconds", run_s);
    json_num(&j, "voltage_v", st.voltage_dV / 10.0);
    json_num(&j, "freq_hz", st.freq_cHz / 100.0);
    json_str(&j, "state", name_state(st.state));
    json_int(&j, "faults", st.faults);
    json_str(&j, "fault_names", name_faults(st.faults, fb, sizeof fb));
    json_str(&j, "notice_names", name_notices(st.faults, fb, sizeof fb));
    json_bool(&j, "multi_motion", (st.faults & SUP_FLAG_MULTI_MOTION) != 0);
    json_num(&j, "true_amplitude_um", f.true_amplitude * 1e6);
    json_num(&j, "observer_amplitude_um", f.obs_amplitude * 1e6);
    json_num(&j, "true_speed_mm_s", f.true_speed * 1e3);
    json_num(&j, "estimated_speed_mm_s", f.est_speed * 1e3);     /* the model's, over the window */
    json_num(&j, "reported_speed_mm_s", st.speed_cmm_s / 100.0); /* Status' now: corrected by the gates */
    json_num(&j, "true_distance_mm", f.true_distance * 1e3);
    json_num(&j, "ns_per_tick", ns);
    json_num(&j, "window_s", f.window_s);
    json_num(&j, "max_beam_difference_v", f.max_beam_diff);
    json_num(&j, "reached_distance_s", reached);
    json_int(&j, "impacts", (long)sim_plant()->impacts);
    json_int(&j, "scenario_failures", failures);
    json_bool(&j, "watchdog_expired", g_hw.wd_expired);
    /* the closed loop and the tracked resonance */
    json_str(&j, "mode", rg.mode == REG_SPEED ? "speed" : rg.mode == REG_AMPLITUDE ? "amplitude" : "open-loop");
    json_bool(&j, "saturated", (rg.flags & REG_FLAG_SATURATED) != 0);
    json_num(&j, "resonance_hz", rg.resonance_cHz / 100.0);
    json_bool(&j, "resonance_tracked", (rg.flags & REG_FLAG_TRACKED_VALID) != 0);
    json_bool(&j, "sensor_fallback", (rg.flags & REG_FLAG_SENSOR_FALLBACK) != 0);
    json_bool(&j, "model_disagrees", (rg.flags & REG_FLAG_MODEL_DISAGREES) != 0);
    json_bool(&j, "plant_changed", (rg.flags & REG_FLAG_PLANT_CHANGED) != 0);
    json_num(&j, "reported_speed_mm_s", regulator_reported_speed(&st) / 100.0);
    json_num(&j, "plant_stiffness_factor", sim_plant()->stiffness);
    machine_json(&j); /* the outputs, the inputs' counters, the uid; the track's figures */
    json_end(&j);
}
