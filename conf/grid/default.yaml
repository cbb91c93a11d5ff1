# Default map: the defaults of GridConfig (drillsweep/config.py, where its range and
# steps are), not restated here. It covers Table 2's three points and the experiment
# point (ω0 = 6, ν = 1) with margin, about 2 350 points, about 30 s for both models on
# 2 cores.
defaults:
  - grid_schema
