# Improved model: each cutter row's cutting force times the sawtooth of eq. 17. Its
# options' defaults are ImprovedLaw's (drillsweep/laws/improved.py), not restated here:
#   model.n_rows: cutter rows, evenly spaced from the axis to the gauge (not in the paper)
#   model.crushing_angle: rock crushing angle ψ [deg] (section 4 of the paper)
#   model.sawtooth_peak: peak of S; 2.0 keeps the mean cutting force of eq. 2
#   model.sawtooth: sawtooth, or unity (S = 1, which reproduces the original model)
#   model.stationary_state: mean_force, the mean cutting force's equilibrium; or eq2,
#     the original law's
#   model.chip_cutoff [Hz]: a row breaking chips faster acts by its mean force (all of
#     it from twice the cutoff); 0: none
#   model.resolved_chip_steps: and so does one whose chips take fewer steps than this;
#     0: exact step averages
defaults:
  - improved_schema
