# SPDX-License-Identifier: MIT
# Steady tracking RMS against encoder noise on the pmslm axis, for each Q filter, SMC and PID.
# Variables: dat (qfilter_bench.py's qfilter_noise.dat: noise, then one column per law), out.
load dir.'common.gp'
set datafile separator whitespace
set output out
set title "pmslm tracking, r = 50 sin(2 pi 0.25 t) mm: steady RMS error against encoder noise (mean of 5 seeds)"
set xlabel "encoder noise (counts RMS, 1 count = 5 um)"
set ylabel "steady RMS e (um)"
set logscale y
set key left top
plot dat using 1:2 with linespoints lw 2 title "SMRC, Q off (paper)", \
     dat using 1:3 with linespoints lw 2 title "SMRC, fir3", \
     dat using 1:4 with linespoints lw 2 title "SMRC, fir5", \
     dat using 1:5 with linespoints lw 2 title "SMRC, fir9", \
     dat using 1:6 with linespoints lw 2 title "SMRC, fir13", \
     dat using 1:7 with linespoints lw 2 title "SMC (16)", \
     dat using 1:8 with linespoints lw 2 title "PID + feed-forward"
