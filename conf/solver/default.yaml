# Time stepping and classification (SI units); see docs/model.md.
defaults:
  - solver_schema

dt: 1.0e-3                    # time step [s]
duration: 60.0                # run length [s]
window: 20.0                  # evaluation window at the end of the run [s]
integrator: linear_acceleration   # or rk4
depth_of_cut: surface         # or delay (eq. 6 on the bit's own history)
rest_torque: proportional     # friction torque at axial rest: α T_f, or full (T_f)
kick: 1.1                     # Φ̇(0+) = kick Ω0 (eq. 22)
axial_kick: 1.0               # U̇(0+) = axial_kick V0 (eq. 21)
stationary_tolerance: 1.0e-3  # relative deviation below which a run is stationary
bounce_tolerance: 1.0e-2      # lift-off counts as bit-bounce beyond this clearance / d0
decay_rate: 0.025             # a deviation decaying this fast [1/s] between the window halves ...
decay_ceiling: 0.05           # ... and below this is stationary (labels.py)
early_stop: true              # stop once the perturbation has died out
early_stop_tolerance: 1.0e-4    # at most stationary_tolerance / 10
check_interval: 1.0           # [s]
settle_stop: true             # stop once the motion has settled (its window halves agree)
settle_tolerance: 0.01        # extremes' drift, continued to the end of the run, / range
settle_fraction_tolerance: 0.03   # means (/ range) and time fractions, half to half
settle_checks: 3              # checks in a row
coarse_steps: 1               # steps of dt one step spans in smooth phases (1: none)
coarse_method: linear_acceleration   # their method (original law only), or rk4 (both laws)
coarse_after_events: false    # rk4: after the first contact event too (else only before it)
min_steps_per_delay: 10.0     # dt <= t_n0 / this, checked before any work
surface_nodes_per_step: 2.0
iteration_tolerance: 1.0e-9
max_iterations: 20
