# Table 1 of the paper (the parameters of Nandakumar & Wiercigroch 2013), SI units: the
# defaults of DrillString (drillsweep/parameters.py, where each field's unit, symbol and
# bounds are), which this file does not restate:
#   axial_stiffness K_a [N/m], pipe_mass M_dp [kg], bha_mass M_bha [kg],
#   torsional_stiffness K_t [N*m/rad], pipe_inertia I_dp [kg*m^2], bha_inertia
#   I_bha [kg*m^2], pipe_lumping_fraction f (M = M_bha + f M_dp, I = I_bha + f I_dp),
#   axial_damping_ratio ζ_a, torsional_damping_ratio ζ_t, bit_radius a [m],
#   wear_flat_length l [m], rock_specific_energy ε [Pa], contact_pressure σ [Pa],
#   friction_coefficient μ, cutting_inclination ξ, wear_flat_orientation γ (not in
#   Table 1), n_blades n, reference_velocity v_ref [m/s] (V0 = ν v_ref, fitted to Table 2)
defaults:
  - drillstring_schema
