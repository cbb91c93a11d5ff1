"""The equations of motion of the string (eqs. 7-8) for given forces on the bit.

    M Ü = W0 − C_a U̇ − K_a (U − V0 t) − W,      I Φ̈ = −C_t Φ̇ − K_t (Φ − Ω0 t) − T

with W and T the bit-rock forces of the law (``laws/``). A bit torsionally stuck has
Φ̈ = 0 and one axially at rest Ü = 0: the rock then carries the reaction, which
``reactions`` recovers from the same equations.
"""

from .jit import leaf
from .layout import (
    P_CA,
    P_CT,
    P_INERTIA,
    P_INV_INERTIA,
    P_INV_MASS,
    P_KA,
    P_KT,
    P_MASS,
    P_OMEGA0,
    P_V0,
    P_W0,
)


@leaf
def accelerations(par, t, u, v, phi, w, bit_weight, bit_torque, stick, rest):
    """(Ü, Φ̈) for the bit-rock forces (W, T) in the given contact modes.

    Divides by the inertias through their reciprocals, stored in ``par``: a step is one
    long chain of dependent operations, and a division's latency is several
    multiplications'.
    """
    a_phi = 0.0
    if not stick:
        torque = -par[P_CT] * w - par[P_KT] * (phi - par[P_OMEGA0] * t)
        torque -= bit_torque
        a_phi = torque * par[P_INV_INERTIA]
    a_u = 0.0
    if not rest:
        force = par[P_W0] - par[P_CA] * v - par[P_KA] * (u - par[P_V0] * t)
        force -= bit_weight
        a_u = force * par[P_INV_MASS]
    return a_u, a_phi


@leaf
def reactions(par, t, u, v, phi, w, a_u, a_phi):
    """(weight on bit [N], torque on bit [N m]) that give the accelerations (Ü, Φ̈).

    The forces the step used, set-valued reactions in stick and rest included.
    """
    weight = par[P_W0] - par[P_CA] * v - par[P_KA] * (u - par[P_V0] * t) - par[P_MASS] * a_u
    torque = -par[P_CT] * w - par[P_KT] * (phi - par[P_OMEGA0] * t) - par[P_INERTIA] * a_phi
    return weight, torque
