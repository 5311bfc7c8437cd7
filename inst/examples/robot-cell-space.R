# The parameter space of the example robot cell (robot-cell.py): approach speed (m/s),
# gripping force (N) and grasp depth below the part's top (m).
space <- dcf::dcf_space(speed = c(0.05, 0.5), force = c(5, 40), depth = c(0, 0.03))
