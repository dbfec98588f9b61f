# SPDX-License-Identifier: MIT
# Figure 7: positioning 0 -> 40 mm on the pmslm axis, SMC (16): response and error.
# Variables: csv, out.
load dir.'common.gp'
set terminal pngcairo size 900,700 font "sans,11"
set output out
set multiplot layout 2,1 title "pmslm-positioning: S-curve 0 -> 40 mm, SMC (16), rho = 0.8, eps = 0.005, delta = 0.01"
set ylabel "position (mm)"
set key bottom right
plot csv using 2:3 every ::1 with lines lw 2 title "r", csv using 2:4 every ::1 with lines lw 1 title "y (encoder)"
set xlabel "t (s)"
set ylabel "e = x - r (um)"
set yrange [-15:15]
set key top right
plot csv using 2:($5*1000) every ::1 with lines lw 1 lc rgb "#d62728" title "error", \
     10 with lines dt 2 lc rgb "black" title "+-2 counts", -10 with lines dt 2 lc rgb "black" notitle
unset multiplot
