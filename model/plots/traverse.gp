# Fig. 9a: the part over the 34 mm platform.
# Inputs: DATA (traverse CSV), OUT (png), TITLE
set terminal pngcairo size 900,600 font ",10"
set output OUT
set datafile separator ","
set title TITLE
set grid
set xlabel "time (s)"
set ylabel "part displacement (mm)"
set key top left
plot DATA using 1:2 skip 1 with lines lw 2 title "model", \
     "-" using 1:2 with points pt 7 ps 1.5 title "paper: 34 mm in 4.96 s (model), 5.01 s (one run)"
4.96 34
5.01 34
e
