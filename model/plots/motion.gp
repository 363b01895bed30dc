# Figs. 7 and 8: two drive cycles of platform and part motion.
# Inputs: DATA (trajectory CSV), OUT (png), TITLE
set terminal pngcairo size 900,1100 font ",10"
set output OUT
set datafile separator ","
set multiplot layout 4,1 title TITLE
set grid
set key top right
set xlabel ""
set ylabel "vertical (um)"
plot DATA using 1:2 skip 1 with lines lw 2 title "platform", \
     DATA using 1:3 skip 1 with lines lw 1.5 dt 2 title "part"
set ylabel "platform vertical accel. (m/s^2)"
plot DATA using 1:4 skip 1 with lines lw 2 title "platform", -9.81 with lines dt 3 lc rgb "black" title "-g"
set ylabel "horizontal (um)"
plot DATA using 1:5 skip 1 with lines lw 2 title "platform", \
     DATA using 1:6 skip 1 with lines lw 1.5 title "part"
set xlabel "time (ms)"
set ylabel "part horizontal speed (mm/s)"
plot DATA using 1:7 skip 1 with lines lw 2 title "part"
unset multiplot
