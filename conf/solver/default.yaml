# Time stepping and classification (SI units): the defaults of SolverOptions
# (drillsweep/solver.py, where each option is described), which this file does not
# restate; see docs/model.md. Among them:
#   dt, duration, window [s]: time step, run length, evaluation window at the run's end
#   integrator: linear_acceleration or rk4; depth_of_cut: surface, or delay (eq. 6 on
#     the bit's own history); rest_torque: proportional (α T_f at axial rest) or full
#   kick, axial_kick: Φ̇(0+) = kick Ω0 (eq. 22), U̇(0+) = axial_kick V0 (eq. 21)
#   stationary_tolerance, bounce_tolerance, decay_rate [1/s], decay_ceiling: the label
#     rules (drillsweep/labels.py)
#   early_stop, early_stop_tolerance (at most stationary_tolerance / 10), check_interval
#     [s]; settle_stop, settle_tolerance, settle_fraction_tolerance, settle_checks: the
#     stops of a run whose perturbation died out or whose motion settled
#   coarse_steps, coarse_method, coarse_after_events: steps of several dt in smooth phases
#   min_steps_per_delay: dt <= t_n0 / this, checked before any work
#   surface_nodes_per_step, iteration_tolerance, max_iterations
defaults:
  - solver_schema
