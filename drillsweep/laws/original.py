"""The original bit-rock law (Nandakumar & Wiercigroch 2013; eqs. 1-3 of the paper).

Cutting forces T_c = ε a² d / 2 and W_c = ξ ε a d, with d the total depth of cut per
revolution (eq. 6); friction on the wear flats W_f = σ a l and T_f = μ γ a W_f / 2
(eq. 3). The switching of eqs. 7-8:

    W = W_c H(Φ̇) H(d) + W_f H(U̇) H(d),   T = T_c H(d) H(Φ̇) + T_f sgn(Φ̇) H(U̇) H(d)

with the reading of docs/model.md: within one step the kernel evaluates the switches
once, at the predicted end of the step, and keeps them for the corrections, so that the
implicit step solves a smooth problem; a switch inside a step is resolved by the contact
logic at its end (``numerics/contacts.py``), where a bit at rest takes the set-valued
reaction (``holding_limits``).
"""

from dataclasses import dataclass

import numpy as np

from ..numerics.contacts import in_contact
from ..numerics.jit import leaf, part
from ..parameters import DrillString
from .base import (
    BitRockLaw,
    eq2_cutting,
    inverse_of_eq10,
    law_parts,
    linear_cutting_coupling,
    scaled_eq2_state,
    wear_flats,
)

# layout of the law's kernel parameters
L_KW, L_KTC, L_WF, L_TF = 0, 1, 2, 3  # W_c / d [N/m], T_c / d [N], W_f [N], T_f [N m]
N_LAW_PAR = 4


def law_parameters(drillstring: DrillString, size: int = N_LAW_PAR) -> np.ndarray:
    """The constants of eqs. 2-3 in the law's layout (``size`` leaves room for more)."""
    lp = np.zeros(size)
    lp[L_KW] = eq2_cutting(drillstring).weight
    lp[L_KTC] = eq2_cutting(drillstring).torque
    lp[L_WF] = wear_flats(drillstring).weight
    lp[L_TF] = wear_flats(drillstring).torque
    return lp


# ---- kernel functions --------------------------------------------------------------


@part
def switching(d, v, w, stick, rest):
    """(cutting torque on, friction torque sign, cutting weight on, friction weight on).

    The Heaviside and sign factors of eqs. 7-8 as floats, for a bit in the given contact
    modes: a stuck bit carries no cutting or friction torque (its torque is the reaction
    ``holding_limits`` bounds), a resting bit no wear-flat weight.
    """
    cut_t = 0.0
    fric_t = 0.0
    cut_w = 0.0
    fric_w = 0.0
    if in_contact(d, rest):  # d > 0, or d = 0 at axial rest
        if not stick and w >= 0.0:
            cut_t = 1.0
        if not stick and (v >= 0.0 or rest):
            fric_t = 1.0 if w > 0.0 else (-1.0 if w < 0.0 else 0.0)
        if not rest and (w >= 0.0 or stick):
            cut_w = 1.0
        if not rest and v >= 0.0:
            fric_w = 1.0
    return cut_t, fric_t, cut_w, fric_w


@part
def bit_forces(lp, d, f_torque, f_weight, branches):
    """(weight on bit [N], torque on bit [N m]) of the switched terms of eqs. 7-8."""
    cut_t, fric_t, cut_w, fric_w = branches
    weight = cut_w * lp[L_KW] * d * f_weight + fric_w * lp[L_WF]
    torque = cut_t * lp[L_KTC] * d * f_torque + fric_t * lp[L_TF]
    return weight, torque


@part
def holding_limits(lp, d, f_torque, f_weight):
    """For a bit at rest in contact: what the rock can resist.

    (forward torque capacity T_c + T_f, backward T_f, cutting weight W_c, largest
    wear-flat reaction W_f).
    """
    return lp[L_KTC] * d * f_torque + lp[L_TF], lp[L_TF], lp[L_KW] * d * f_weight, lp[L_WF]


@leaf
def cutting_per_depth(lp):
    """(W_c / d, T_c / d): the cutting forces are these times d and the law's factors."""
    return lp[L_KW], lp[L_KTC]


@leaf
def factors(lp, rows, phases, turned, depth):
    """Eq. 2 has no factor: (1, 1)."""
    return 1.0, 1.0


@leaf
def factors_are_steady(lp, rows, turned, depth):
    """Eq. 2's factors are constant: always."""
    return True


@leaf
def advance(lp, rows, phases, turned, depth):
    """Eq. 2 carries no phase."""
    return


@leaf
def start_phases(lp, rows, phases):
    """Eq. 2 carries no phase."""
    return


PARTS = law_parts(
    start_phases=start_phases,
    switching=switching,
    bit_forces=bit_forces,
    holding_limits=holding_limits,
    cutting_per_depth=cutting_per_depth,
    factors=factors,
    factors_are_steady=factors_are_steady,
    advance=advance,
    STEP_AVERAGED=False,
)


@dataclass(frozen=True)
class OriginalLaw(BitRockLaw):
    """Eq. 2: cutting forces proportional to the depth of cut; no options."""

    name = "original"
    parts = PARTS

    def kernel_parameters(self, drillstring: DrillString, dt: float):
        return law_parameters(drillstring), np.zeros((7, 1))

    def stationary(self, drillstring: DrillString, rotation_speed: float, feed_velocity: float):
        """Eq. 9 and the static twist with W_c(d0), T_c(d0) of eq. 2."""
        return scaled_eq2_state(drillstring, rotation_speed, feed_velocity, 1.0)

    def feed_from_weight_on_bit(self, drillstring, weight_on_bit, rotation_speed):
        """Eq. 10: V0 = (W0 − W_f) / (C_a + 2π ξ ε a / Ω0)."""
        return inverse_of_eq10(
            drillstring, weight_on_bit, rotation_speed, eq2_cutting(drillstring).weight
        )

    def coupling(self, drillstring: DrillString, ratio):
        return linear_cutting_coupling(
            drillstring.n_blades,
            eq2_cutting(drillstring).weight,
            eq2_cutting(drillstring).torque,
            ratio,
        )
