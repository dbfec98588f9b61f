# SPDX-License-Identifier: MIT
# Per-period RMS tracking error on the pmslm axis while SMRC learns, SMC and PID beside it.
# Variables: dat (columns: period, smc, smrc, pid in mm), out.
load dir.'common.gp'
set datafile separator whitespace
set output out
set title "pmslm tracking, r = 50 sin(2 pi 0.25 t) mm: RMS error per period (N = 400)"
set xlabel "period"
set ylabel "RMS e (um)"
set logscale y
set xtics 1
plot dat using 1:($2*1000) with linespoints lw 2 title "SMC (16)", \
     dat using 1:($3*1000) with linespoints lw 2 title "SMRC (18)", \
     dat using 1:($4*1000) with linespoints lw 2 title "PID + feed-forward"
