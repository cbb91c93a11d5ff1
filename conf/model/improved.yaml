# Improved model: each cutter row's cutting force times the sawtooth of eq. 17.
defaults:
  - improved_schema

name: improved
n_rows: 6               # cutter rows, evenly spaced from the axis to the gauge (not in the paper)
crushing_angle: 135.0   # rock crushing angle ψ [deg] (section 4 of the paper)
sawtooth_peak: 1.0      # peak of S; 2.0 keeps the mean cutting force of eq. 2
sawtooth: sawtooth      # "unity": S = 1, which reproduces the original model
stationary_state: mean_force  # the mean cutting force's equilibrium; eq2: the original law's
chip_cutoff: 16.0       # [Hz] a row breaking chips faster acts by its mean force (all of it from 2x); 0: none
resolved_chip_steps: 16.0  # and so does one whose chips take fewer steps than this; 0: exact step averages
