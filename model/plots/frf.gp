# Fig. 4b: horizontal frequency response of the platform (voltage in).
# Inputs: DATA (frf CSV), OUT (png), TITLE
set terminal pngcairo size 900,700 font ",10"
set output OUT
set datafile separator ","
set multiplot layout 2,1 title TITLE
set logscale xy
set grid
set ylabel "horizontal gain (um/V)"
set xrange [10:1000]
plot DATA using 1:2 skip 1 with lines lw 2 title "model"
unset logscale y
set xlabel "frequency (Hz)"
set ylabel "phase (deg)"
plot DATA using 1:3 skip 1 with lines lw 2 title "model"
unset multiplot
