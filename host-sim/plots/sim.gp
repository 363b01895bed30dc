# make sim's figure: the firmware on the simulated feeder crossing 34 mm.
# Inputs: TRACE (host-sim --trace CSV), SPEED (20 ms bins: t, true, estimated), OUT (png)
set terminal pngcairo size 1000,1200 font ",10"
set output OUT
set datafile separator ","
set multiplot layout 3,1 title "host-sim: the firmware drives the feeder at 150 V / 250 Hz until the part has crossed 34 mm"
set grid
set key top left

set xlabel "time (s)"
set ylabel "part position (mm)"
plot TRACE using 1:11 skip 1 every 10 with lines lw 2 title "simulated part (true)", \
     TRACE using 1:18 skip 1 every 10 with lines lw 1.5 dt 2 title "firmware estimate", \
     34 with lines lc rgb "black" dt 3 title "34 mm (paper: 4.96 s predicted, 5.01 s measured)"

set ylabel "part speed (mm/s)"
set key bottom right
set yrange [0:8]
plot SPEED using 1:2 with lines lw 2 title "simulated part (true, 20 ms means)", \
     SPEED using 1:3 with lines lw 1.5 title "firmware estimate (20 ms means)", \
     6.85 with lines lc rgb "black" dt 3 title "paper: 6.85 mm/s"
set yrange [*:*]

T0 = 3.0
set xlabel sprintf("time after %.1f s (ms): two drive cycles", T0)
set ylabel "vertical position (um)"
set y2label "part above the platform (um)"
set y2tics
set y2range [0:1]
set key top right
W(t) = (t >= T0 && t <= T0 + 0.0081) ? (t - T0) * 1e3 : 1/0
plot TRACE using (W($1)):16 skip 1 with lines lw 2 title "platform", \
     TRACE using (W($1)):17 skip 1 with lines lw 1.5 dt 2 title "part (true)", \
     TRACE using (W($1)):($17 - $16) skip 1 axes x1y2 with lines lw 1.5 title "part above platform (true, right axis)", \
     TRACE using (W($1)):($15 * 0.5 - 2.5) skip 1 with steps lw 1 title "firmware's stage: -2.5 stick, -2 flight, -1.5 impact"
unset multiplot
