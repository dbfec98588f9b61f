# SPDX-License-Identifier: MIT
# Figures 1-5: s[k] of a paper case with +-Delta_AL, +-Delta_QSM and +-Delta_MDR.
# Variables: csv, out, ncase, eps, delta, al, qsm, mdr.
load dir.'common.gp'
set output out
set title sprintf("Paper case %d: rho = 0.4, eps = %g, delta = %g, Delta = 0.2", ncase, eps, delta)
set xlabel "k (samples, Ts = 10 ms)"
set ylabel "s[k]"
set yrange [-1.3*mdr:1.3*mdr]
set key outside right
plot csv using 1:6 every ::1 with lines lw 1 lc rgb "#1f77b4" title "s[k]", \
     al with lines dt 2 lw 2 lc rgb "#d62728" title "+-Delta_{AL}", -al with lines dt 2 lw 2 lc rgb "#d62728" notitle, \
     qsm with lines dt 1 lw 2 lc rgb "#2ca02c" title "+-Delta_{QSM}", -qsm with lines dt 1 lw 2 lc rgb "#2ca02c" notitle, \
     mdr with lines dt 4 lw 2 lc rgb "#9467bd" title "+-Delta_{MDR}", -mdr with lines dt 4 lw 2 lc rgb "#9467bd" notitle
