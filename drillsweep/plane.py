"""The dimensionless operating plane (ω0, ν) and its dimensional counterpart (Ω0, V0).

Reference [15] of the paper maps stability in the plane of the dimensionless rotation
speed ω0 and feed ν. The conversion used here reproduces all rows of the paper's Table 2
and its experiment point (ω0 = 6, ν = 1 ↔ Ω0 = 17.13 rad/s, V0 = 0.98 mm/s):

    Ω0 = ω0 ω_t,            ω_t = √(K_t / I)                 [rad/s]
    V0 = ν v_ref,           v_ref = DrillString.reference_velocity  [m/s]

No length scale built from Table 1 reproduces v_ref exactly (K_t ω_t / (n ε a²) is 2 %
off), so v_ref is a configurable constant fitted to Table 2 (default 9.78e-4 m/s).
"""

import math

import numpy as np

from .parameters import DrillString
from .validation import ParameterError


def _as_checked_array(field: str, values, *, strictly_positive: bool) -> np.ndarray:
    if isinstance(values, float | int):  # one point: the sweep's path, checked without numpy
        value = float(values)
        if math.isfinite(value) and (value > 0.0 or (not strictly_positive and value == 0.0)):
            return np.float64(value)
    array = np.asarray(values, dtype=float)
    bad = ~np.isfinite(array) | ((array <= 0.0) if strictly_positive else (array < 0.0))
    if np.any(bad):
        first = array[bad].flat[0]
        allowed = "finite values > 0" if strictly_positive else "finite values >= 0"
        raise ParameterError(field, float(first), allowed, "1")
    return array


def check_plane_point(omega0, nu) -> tuple[np.ndarray, np.ndarray]:
    """Validate dimensionless coordinates: ω0 > 0 (the bit must turn), ν >= 0."""
    return (
        _as_checked_array("omega0", omega0, strictly_positive=True),
        _as_checked_array("nu", nu, strictly_positive=False),
    )


def to_dimensional(omega0, nu, drillstring: DrillString | None = None):
    """Return (Ω0 [rad/s], V0 [m/s]) for dimensionless (ω0, ν); arrays broadcast."""
    ds = drillstring or DrillString()
    omega0, nu = check_plane_point(omega0, nu)
    rotation_speed = omega0 * ds.torsional_natural_frequency
    feed_velocity = nu * ds.reference_velocity
    return _scalar_or_array(rotation_speed), _scalar_or_array(feed_velocity)


def to_dimensionless(rotation_speed, feed_velocity, drillstring: DrillString | None = None):
    """Return (ω0, ν) for dimensional (Ω0 [rad/s], V0 [m/s]); arrays broadcast."""
    ds = drillstring or DrillString()
    rotation_speed = _as_checked_array("rotation_speed", rotation_speed, strictly_positive=True)
    feed_velocity = _as_checked_array("feed_velocity", feed_velocity, strictly_positive=False)
    omega0 = rotation_speed / ds.torsional_natural_frequency
    nu = feed_velocity / ds.reference_velocity
    return _scalar_or_array(omega0), _scalar_or_array(nu)


def _scalar_or_array(array: np.ndarray):
    return float(array) if array.ndim == 0 else array
