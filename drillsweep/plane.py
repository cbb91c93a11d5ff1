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

# the dimensionless operating window the code accepts: far beyond any drilling (Table 2
# spans ω0 2.9-9.2, ν 0.6-1.4), and small enough that a run's buffers stay finite
OMEGA0_RANGE = (1e-3, 1e3)
NU_MAX = 1e3


def _as_checked_array(field: str, values, low: float, high: float, low_open: bool = False):
    """``values`` as a float array (a numpy scalar for one number), or a ParameterError.

    Every value must be a real number in [low, high] (or (low, high] with ``low_open``).
    """
    allowed = f"real numbers in {'(' if low_open else '['}{low:g}, {high:g}]"

    def inside(x):
        return (x > low if low_open else x >= low) & (x <= high)

    if isinstance(values, float | int) and not isinstance(values, bool):
        value = float(values)  # one point: the sweep's path, checked without numpy
        if math.isfinite(value) and inside(value):
            return np.float64(value)
    if values is None or isinstance(values, str | bytes | bool):
        raise ParameterError(field, values, allowed, "1")
    raw = np.asarray(values)
    if raw.dtype.kind not in "iuf":  # strings, booleans, objects: not numbers
        raise ParameterError(field, values, allowed, "1")
    array = raw.astype(float)
    bad = ~np.isfinite(array) | ~inside(array)
    if np.any(bad):
        raise ParameterError(field, float(array[bad].flat[0]), allowed, "1")
    return array


def check_plane_point(omega0, nu) -> tuple[np.ndarray, np.ndarray]:
    """Validate dimensionless coordinates: ω0 in OMEGA0_RANGE (the bit turns), ν in [0, NU_MAX]."""
    return (
        _as_checked_array("omega0", omega0, *OMEGA0_RANGE),
        _as_checked_array("nu", nu, 0.0, NU_MAX),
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
    rotation_speed = _as_checked_array("rotation_speed", rotation_speed, 0.0, math.inf, True)
    feed_velocity = _as_checked_array("feed_velocity", feed_velocity, 0.0, math.inf)
    omega0 = rotation_speed / ds.torsional_natural_frequency
    nu = feed_velocity / ds.reference_velocity
    return _scalar_or_array(omega0), _scalar_or_array(nu)


def _scalar_or_array(array: np.ndarray):
    return float(array) if array.ndim == 0 else array
