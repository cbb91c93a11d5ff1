"""The linear theory over a sweep's points: the growth rate of its rightmost root, the
map's ``linear_growth_rate`` (``linear_stability.py``)."""

import numpy as np

from ..linear_stability import growth_rates, linear_stability_map
from ..refine import refine_values
from .spec import SweepSpec


def linear_growth_rates(spec: SweepSpec) -> np.ndarray | None:
    """The linear theory's growth rate at every point, or None for a law without one."""
    rates, computed = [], {}
    for index, physics in enumerate(spec.slices):
        law, drillstring = physics.law, physics.drillstring
        if law.coupling(drillstring, np.ones(1)) is None:
            return None
        if (law, drillstring) not in computed:  # slices that differ in the solver only
            if spec.refine:
                rate = _refined_growth_rates(spec, index, law)
            elif spec.in_omega0_nu:  # the plane's grid at once, as the linear map computes it
                linear = linear_stability_map(spec.omega0, spec.nu, drillstring, law=law)
                rate = linear["growth_rate"].values.ravel()
            else:
                rate = growth_rates(*spec.slice_points(index), drillstring, law=law)
            computed[law, drillstring] = rate
        rates.append(computed[law, drillstring])
    return np.concatenate(rates).reshape(spec.shape)


def _refined_growth_rates(spec: SweepSpec, index: int, law) -> np.ndarray:
    """The growth rate over slice ``index``'s plane by adaptive refinement on its sign.

    The linear theory costs a spectral eigenvalue problem per point (about 0.2 ms), as
    much as the 1000 × 1000 refined map's runs; the rate is a continuous function of the
    plane, and what the map needs of it is where its sign changes. Refinement
    (``refine.refine_values``, with the sweep's levels) computes it on the coarse lattice
    and wherever the sign of a rectangle's corners differs, and interpolates the rest.
    """
    omega0, nu = spec.slice_points(index)
    drillstring = spec.slices[index].drillstring

    def compute(flat):
        return growth_rates(omega0[flat], nu[flat], drillstring, law=law)

    values, _ = refine_values(1, spec.plane_shape, spec.refine, compute, lambda x: x < 0.0)
    return values.ravel()
