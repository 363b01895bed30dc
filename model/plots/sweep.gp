# A measured sweep against the fitted model's acceleration FRF.
# Inputs: MEAS (SWEEP.csv: freq_hz,gain_m_s2_per_V,phase_deg[,voltage_V]),
#         MODEL (the same columns, the fitted model on a fine grid:
#         `feeder-model sweep`), OUT (png), TITLE, RES (optional: the
#         resonance found, Hz, marked on both plots; 0 none).
# Phase: the acceleration against the drive sine (+90 deg at the
# resonance; model/fit.h).
set terminal pngcairo size 900,700 font ",10"
set output OUT
set datafile separator ","
set multiplot layout 2,1 title TITLE
set grid
set autoscale xfix
set key top left
if (exists("RES") && RES > 0) {
    set arrow 1 from RES, graph 0 to RES, graph 1 nohead dashtype 2 linewidth 1.5 linecolor rgb "red"
    set label 1 sprintf("resonance %.2f Hz", RES) at RES, graph 0.93 offset 0.8, 0 textcolor rgb "red"
}
set ylabel "acceleration gain (m/s^2 per V)"
set logscale y
plot MODEL using 1:2 skip 1 with lines lw 2 title "fitted model", \
     MEAS using 1:2 skip 1 with points pt 7 ps 0.6 title "measured"
unset logscale y
set xlabel "frequency (Hz)"
set ylabel "phase (deg)"
set yrange [-180:180]
set ytics 45
plot MODEL using 1:3 skip 1 with lines lw 2 title "fitted model", \
     MEAS using 1:3 skip 1 with points pt 7 ps 0.6 title "measured"
unset multiplot
