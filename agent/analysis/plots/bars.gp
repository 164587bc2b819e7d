# Mean hits per episode over all episodes, one bar per agent with its 95% confidence interval
# (paper Fig. 6 left). Drawn by bootstrap::analysis::WritePlots, which writes the variables
# below in front of this template:
#   datafile   rows "position name mean ci95_low ci95_high", name double-quoted
#   outfile    the PNG to write
#   title_text the chart title
#   ylabel_text the y axis label (it says how the error bars are clipped)
set terminal pngcairo size 960,600 enhanced font "Sans,11"
set output outfile
set title title_text
set ylabel ylabel_text
set grid ytics
set yrange [0:*]
set xtics rotate by -30 noenhanced
set bmargin 6
set boxwidth 0.6
set style fill solid 0.6 border -1
plot datafile using 1:3:xtic(2) with boxes lc rgb "#4477aa" notitle, \
     '' using 1:3:4:5 with yerrorbars lc rgb "black" pt 0 ps 0 lw 1.5 notitle
