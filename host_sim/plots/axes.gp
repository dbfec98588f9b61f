# SPDX-License-Identifier: MIT
# The any-axis table (axes_bench.py): steady RMS error of SMRC, SMC and the tuned PID per axis,
# each with that axis's identified model; the line is the SMRC's RMS target (2.5 um).
# Variables: dat (axes_bench.py's axes.dat: label, then SMRC, SMC, PID RMS in um), out.
load dir.'common.gp'
set datafile separator "\t"
set terminal pngcairo size 1100,520 font "sans,10"
set output out
set termoption noenhanced
set rmargin 8
set bmargin 5
set title "Tracking on eight axes, each with its own identified model: steady RMS error (periods 3..8)"
set ylabel "steady RMS e (um, log)"
set logscale y
set yrange [0.5:5000]
set style data histograms
set style histogram clustered gap 1
set style fill solid 0.8 border -1
set boxwidth 0.9
set xtics rotate by -20 scale 0
set key left top
plot dat using 2:xtic(1) title "SMRC (design step's defaults)", \
     '' using 3 title "SMC (lag-1 surface)", \
     '' using 4 title "PID + feed-forward, tuned from the model", \
     2.5 with lines dt 2 lw 2 lc rgb "black" title "SMRC target 2.5 um"
