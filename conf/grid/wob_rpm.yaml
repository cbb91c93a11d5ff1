# The driller's plane: weight on bit W0 [kN] (rows) × rotary speed [rpm] (columns). Each
# point is drilled at the feed that gives that weight in stationary drilling (eq. 10 of
# the chosen law, inverted), and the map keeps its ω0 and ν as coordinates. The range
# holds Table 2's points (80-251 rpm, 8.2-10.9 kN) and the experiment point (164 rpm,
# 8.5-9.2 kN) with margin; above W_f = 7.78 kN, the weight the wear flats carry.
# 31 × 29 points, about 10 s per model on 2 cores.
defaults:
  - grid_schema

plane: wob_rpm
weight_on_bit_min: 8.0
weight_on_bit_max: 20.0
n_weight_on_bit: 31    # step 0.4 kN
rotary_speed_min: 20.0
rotary_speed_max: 300.0
n_rotary_speed: 29     # step 10 rpm
