# The driller's plane: weight on bit W0 [kN] (rows) × rotary speed [rpm] (columns). Each
# point is drilled at the feed that gives that weight in stationary drilling (eq. 10 of
# the chosen law, inverted), and the map keeps its ω0 and ν as coordinates. The range and
# steps are GridConfig's defaults (drillsweep/config.py), not restated here: they hold
# Table 2's points and the experiment point with margin, above the weight the wear flats
# carry; 31 × 29 points, about 10 s per model on 2 cores.
defaults:
  - grid_schema

plane: wob_rpm
