# Default map: covers Table 2's three points and the experiment point (ω0 = 6, ν = 1)
# with margin; about 2 350 points, about 30 s for both models on 2 cores.
defaults:
  - grid_schema

omega0_min: 0.5
omega0_max: 12.0
n_omega0: 47      # step 0.25
nu_min: 0.05
nu_max: 2.5
n_nu: 50          # step 0.05
