# SPDX-License-Identifier: MIT
# Figures 8 and 9: histogram of the steady tracking error (k >= k0) on the pmslm axis.
# Variables: csv, out, title_text, k0.
load dir.'common.gp'
set output out
set title title_text
set xlabel "e = x - r (um)"
set ylabel "samples"
binw = 1.0
bin(x) = binw * floor(x / binw) + 0.5 * binw
set boxwidth binw
set style fill solid 0.6
set xrange [-40:40]
plot csv using (bin($5*1000)):($1 >= k0 ? 1 : 0) every ::1 smooth frequency with boxes lc rgb "#1f77b4" notitle
