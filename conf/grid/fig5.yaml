# Fig. 5 of the paper at full resolution: 200 × 200 points over the default grid's
# range (GridConfig, drillsweep/config.py).
defaults:
  - grid_schema

n_omega0: 200
n_nu: 200
