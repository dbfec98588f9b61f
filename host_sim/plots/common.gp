# SPDX-License-Identifier: MIT
# Shared look of the figures. Called with -e "out='...'" and the script's own variables.
set terminal pngcairo size 900,500 font "sans,11"
set datafile separator ","
set grid
set key top right
