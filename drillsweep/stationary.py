"""Stationary (uniform) drilling: the equilibrium whose stability the project maps.

With the bit turning at the top-drive speed and advancing at the feed,

    U = V0 t,   Φ = Φ0 + Ω0 t,   t_n0 = 2π / (n Ω0),   d0 = n V0 t_n0 = 2π V0 / Ω0,

eq. 7 balances with W0 = C_a V0 + W_c(d0) + W_f (eq. 9) and eq. 8 with the static twist
K_t Φ0 = -(C_t Ω0 + T_c(d0) + T_f). Eq. 10 is eq. 9 solved for V0. The cutting forces
at d0 are the law's: each law in ``drillsweep/laws/`` owns its stationary state, and
this module only asks it.
"""

from .laws import LAWS, BitRockLaw, StationaryDrilling, make_law
from .parameters import DrillString
from .plane import check_plane_point, to_dimensional
from .validation import check_choice

__all__ = ["StationaryDrilling", "feed_from_weight_on_bit", "stationary_drilling"]


def _law(model) -> BitRockLaw:
    if isinstance(model, BitRockLaw):
        return model
    check_choice("model", model, tuple(LAWS))
    return make_law(model)


def stationary_drilling(
    omega0: float, nu: float, drillstring: DrillString | None = None, model="original"
) -> StationaryDrilling:
    """Stationary drilling of the law ``model`` (a name or a law) at the point (ω0, ν)."""
    ds = drillstring or DrillString()
    check_plane_point(omega0, nu)
    rotation_speed, feed_velocity = to_dimensional(float(omega0), float(nu), ds)
    return _law(model).stationary(ds, rotation_speed, feed_velocity)


def feed_from_weight_on_bit(
    weight_on_bit: float,
    rotation_speed: float,
    drillstring: DrillString | None = None,
    model="original",
) -> float:
    """Eq. 10 of the law ``model``: the feed V0 [m/s] a weight on bit W0 [N] sustains at Ω0."""
    ds = drillstring or DrillString()
    return _law(model).feed_from_weight_on_bit(ds, weight_on_bit, rotation_speed)
