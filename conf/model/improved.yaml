# Improved model: each cutter row's cutting force times the sawtooth of eq. 17.
defaults:
  - improved_schema

name: improved
n_rows: 6               # cutter rows, evenly spaced from the axis to the gauge (not in the paper)
crushing_angle: 135.0   # rock crushing angle ψ [deg] (section 4 of the paper)
sawtooth_peak: 1.0      # peak of S; 2.0 keeps the mean cutting force of eq. 2
sawtooth: sawtooth      # "unity": S = 1, which reproduces the original model
stationary_state: mean_force  # the mean cutting force's equilibrium; eq2: the original law's
resolved_chip_steps: 16.0  # a row whose chips take fewer steps is blended toward its mean; 0: exact step averages
