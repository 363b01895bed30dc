/* fit_plot.h - a measured sweep against a fitted model: the model's sweep
 * file, and the gnuplot figure (model/plots/sweep.gp) of both. Used by
 * `feeder-model fit --plot` and `feederctl commission --plot`.
 *
 * Host-only code; runs gnuplot (Debian: gnuplot-nox) directly, no shell. */
#ifndef FEEDER_FIT_PLOT_H
#define FEEDER_FIT_PLOT_H

#include <stddef.h>
#include <stdio.h>

#include "model/beam.h"

/* The model's acceleration FRF per volt at np points over f0..f1 in the
 * sweep file's format (model/fit.h), delayed by delay_s: what a sensor
 * with that delay measures. */
void fit_write_sweep_csv(FILE *out, const beam_model *b, double f0, double f1, long np, double delay_s);

/* Writes png: the points of the sweep file sweep_path over the model's
 * gain and phase (1000 points over f0..f1, delayed by delay_s), titled,
 * the resonance res_hz marked on both (0: no mark).
 * 0, or -1 with the reason in err (gnuplot missing or failing, sweep.gp
 * not found, a path with a quote). */
int fit_plot_sweep(const char *png, const char *sweep_path, const beam_model *b, double delay_s, double f0, double f1,
                   double res_hz, const char *title, char *err, size_t errlen);

#endif
