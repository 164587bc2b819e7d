# Mean hits per episode, one curve per agent with its 95% confidence band (paper Fig. 5 and
# Fig. 6 right). Drawn by bootstrap::analysis::WritePlots, which writes the variables
# below in front of this template:
#   datafile   blocks of "episode mean ci95_low ci95_high", one block per agent, separated by
#              two blank lines (gnuplot's index)
#   outfile    the PNG to write
#   n          number of agents; names[1..n] their names, in block order
#   title_text the chart title
#   ylabel_text the y axis label (it says how the bands are clipped)
#   most_hits  the most hits an episode can hold, drawn as a labelled dashed line; -1 = unknown
set terminal pngcairo size 960,600 enhanced font "Sans,11"
set output outfile
set title title_text
set xlabel "Episode"
set ylabel ylabel_text
set key top left box opaque
set grid
set xrange [0.5:*]
set yrange [0:*]
set style fill transparent solid 0.18 noborder
if (most_hits >= 0) {
  set arrow from graph 0, first most_hits to graph 1, first most_hits nohead dt 2 lc "gray40"
  set label "the most hits an episode can hold" at graph 0.99, first most_hits right \
      offset 0, 0.7 textcolor "gray40"
}
plot for [i=1:n] datafile index (i-1) using 1:3:4 with filledcurves lc i notitle, \
     for [i=1:n] datafile index (i-1) using 1:2 with linespoints lc i lw 2 pt 7 ps 0.5 \
         title names[i]
