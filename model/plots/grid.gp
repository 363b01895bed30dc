# Transport speed over a voltage x frequency grid.
# Inputs: DATA (grid CSV: voltage,freq,speed,...), OUT (png), TITLE
set terminal pngcairo size 900,700 font ",10"
set output OUT
set datafile separator ","
set title TITLE
set xlabel "frequency (Hz)"
set ylabel "voltage (V)"
set cblabel "speed (mm/s)"
set palette rgbformulae 33,13,10
set xrange [60:320]
set yrange [0:250]
plot DATA using 2:1:3 skip 1 with image notitle
