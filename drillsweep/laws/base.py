"""What a bit-rock law provides, on the Python side and in the kernel.

A law is a frozen dataclass (its fields are its options, validated on construction and
mirrored by its config group ``conf/model/<name>.yaml``) that owns everything about it:

* ``kernel_parameters(drillstring, dt)``: its constants for the kernel at step ``dt``
  [s], a float array whose layout the law's own kernel functions read, and its per-row
  table (shape (7, K); a law without rows returns a (7, 1) table it never reads);
* ``parts``: its kernel functions, a ``LawParts`` (below), made by ``law_parts``;
* ``stationary(drillstring, rotation_speed, feed_velocity)``: its stationary state;
* ``feed_from_weight_on_bit``: the inverse of its weight-on-bit relation (eq. 10);
* ``coupling(drillstring, ratio)``: the matrix G of its linearisation about the
  stationary state (``linear_stability.py``), or ``None`` where it has none.

The kernel functions (``parts``), all pieces of the step loop (``numerics/jit.py``)
inlined into the kernel assembled for the law (``numerics/kernel.py``), so that the step
loop has no branch on the law:

* ``switching(d, v, w, stick, rest)``: which terms act, (cutting torque on, friction
  torque sign, cutting weight on, friction weight on), from the Heaviside and sign
  factors of eqs. 7-8 (the law's set-valued switching);
* ``bit_forces(lp, d, f_t, f_w, branches)``: (weight on bit, torque on bit) of the
  switched terms;
* ``holding_limits(lp, d, f_t, f_w)``: for a bit at rest, (forward torque the rock can
  resist, backward torque, cutting weight, largest wear-flat reaction);
* ``cutting_per_depth(lp)``: (dW_c/d(d f_w), dT_c/d(d f_t)), the stiffness of the
  cutting forces that the implicit step's quasi-Newton update and predictor use: the
  cutting forces are c d f with f a factor of the law's (one for eq. 2);
* ``factors(lp, rows, phases, turned, depth)``: (f_t, f_w) over a step that turned
  ``turned`` rad from a depth of cut ``depth``;
* ``factors_are_steady(lp, rows, turned, depth)``: whether a step of dt that turns
  ``turned`` rad from ``depth`` has factors that do not depend on the angle turned
  (always for eq. 2; for the sawtooth, where every row acts by its mean force); the
  kernel's higher-order coarse steps need it at every stored step they span, and take
  the factors from ``factors``. A law that overrides ``factors`` with factors that
  depend on the angle turned must override this too;
* ``advance(lp, rows, phases, turned, depth)``: move the law's phases on after an
  accepted step; ``start_phases(lp, rows, phases)``: the phases at t = 0 (``phases``
  is a float array of shape (3, K) that the kernel's caller allocates and the law's
  functions alone read: the improved law's row phases, scratch and pending advance);
* ``STEP_AVERAGED``: whether the factors depend on the angle turned in the step (the
  implicit step then predicts it before the look-up, see ``linear_acceleration.py``);
* ``forces(par, lp, t, u, d, f_t, f_w, branches, stick, rest)``: ``bit_forces`` with the
  friction torque of a bit turning at axial rest read as ``solver.rest_torque`` says
  (``numerics.contacts.make_forces``); ``law_parts`` makes it from the two above.
"""

import math
from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np

from ..numerics.contacts import make_forces
from ..parameters import DrillString
from ..validation import check_real


class WearFlats(NamedTuple):
    """The friction on the wear flats of eq. 3, shared by every law."""

    weight: float  # W_f = σ a l [N]
    torque: float  # T_f = μ γ a W_f / 2 [N m]


def wear_flats(drillstring: DrillString) -> WearFlats:
    """W_f and T_f of eq. 3 for the drill string's bit and rock."""
    ds = drillstring
    weight = ds.contact_pressure * ds.bit_radius * ds.wear_flat_length
    torque = ds.friction_coefficient * ds.wear_flat_orientation * ds.bit_radius * weight / 2.0
    return WearFlats(weight, torque)


class Eq2Cutting(NamedTuple):
    """The cutting forces of eq. 2 per unit depth of cut (d the total depth of cut per
    revolution); the improved law's rows scale them."""

    weight: float  # W_c / d = ξ ε a [N/m]
    torque: float  # T_c / d = ε a² / 2 [N m / m]


def eq2_cutting(drillstring: DrillString) -> Eq2Cutting:
    """W_c / d and T_c / d of eq. 2 for the drill string's bit and rock."""
    ds = drillstring
    return Eq2Cutting(
        ds.cutting_inclination * ds.rock_specific_energy * ds.bit_radius,
        ds.rock_specific_energy * ds.bit_radius**2 / 2.0,
    )


class LawParts(NamedTuple):
    """The kernel-side contract of a bit-rock law: its kernel functions (module
    docstring) and whether its factors are step-averaged."""

    start_phases: Callable
    switching: Callable
    bit_forces: Callable
    holding_limits: Callable
    cutting_per_depth: Callable
    factors: Callable
    factors_are_steady: Callable
    advance: Callable
    STEP_AVERAGED: bool
    forces: Callable


def law_parts(**parts) -> LawParts:
    """A law's ``LawParts`` from its kernel functions (every field but ``forces``, which
    is made here, once per law, from its ``bit_forces`` and ``holding_limits``)."""
    forces = make_forces(parts["bit_forces"], parts["holding_limits"])
    return LawParts(**parts, forces=forces)


def replace_parts(parts: LawParts, **changes) -> LawParts:
    """``parts`` with some kernel functions replaced (``forces`` made anew)."""
    fields_ = {name: getattr(parts, name) for name in LawParts._fields if name != "forces"}
    return law_parts(**{**fields_, **changes})


@dataclass(frozen=True)
class StationaryDrilling:
    """The stationary solution at one operating point (SI units)."""

    rotation_speed: float  # Ω0 [rad/s]
    feed_velocity: float  # V0 [m/s]
    delay: float  # t_n0 = 2π/(nΩ0) [s]
    depth_of_cut: float  # d0, total depth per revolution [m]
    cutting_weight: float  # W_c(d0) [N]
    friction_weight: float  # W_f [N]
    weight_on_bit: float  # W0 = C_a V0 + W_c + W_f (eq. 9) [N]
    cutting_torque: float  # T_c(d0) [N m]
    friction_torque: float  # T_f [N m]
    twist_offset: float  # Φ0 = -(C_t Ω0 + T_c + T_f)/K_t [rad]

    @property
    def torque_on_bit(self) -> float:
        """T0 = T_c(d0) + T_f [N m]."""
        return self.cutting_torque + self.friction_torque


def uniform_drilling(drillstring: DrillString, rotation_speed: float, feed_velocity: float):
    """(t_n0, d0) of uniform drilling: t_n0 = 2π/(nΩ0), d0 = n V0 t_n0 (eqs. 5-6)."""
    delay = drillstring.stationary_delay(rotation_speed)
    return delay, drillstring.n_blades * feed_velocity * delay


def balanced_state(
    drillstring: DrillString,
    rotation_speed: float,
    feed_velocity: float,
    cutting_weight: float,
    cutting_torque: float,
) -> StationaryDrilling:
    """Stationary drilling for given mean cutting forces at d0: W0 from eq. 9, the twist."""
    ds = drillstring
    delay, depth = uniform_drilling(ds, rotation_speed, feed_velocity)
    flats = wear_flats(ds)
    weight_on_bit = ds.axial_damping * feed_velocity + cutting_weight + flats.weight
    twist = -(ds.torsional_damping * rotation_speed + cutting_torque + flats.torque)
    return StationaryDrilling(
        rotation_speed=rotation_speed,
        feed_velocity=feed_velocity,
        delay=delay,
        depth_of_cut=depth,
        cutting_weight=cutting_weight,
        friction_weight=flats.weight,
        weight_on_bit=weight_on_bit,
        cutting_torque=cutting_torque,
        friction_torque=flats.torque,
        twist_offset=twist / ds.torsional_stiffness,
    )


def scaled_eq2_state(
    drillstring: DrillString, rotation_speed: float, feed_velocity: float, factor: float
) -> StationaryDrilling:
    """Stationary drilling for mean cutting forces ``factor`` times eq. 2's at d0."""
    _, depth = uniform_drilling(drillstring, rotation_speed, feed_velocity)
    return balanced_state(
        drillstring,
        rotation_speed,
        feed_velocity,
        factor * eq2_cutting(drillstring).weight * depth,
        factor * eq2_cutting(drillstring).torque * depth,
    )


class BitRockLaw:
    """Base of the bit-rock laws (see the module docstring for what a law provides).

    Subclasses are frozen dataclasses with a class attribute ``name`` (the value of
    ``model.name``) and ``parts`` (the namespace of kernel functions).
    """

    name = "base"
    parts = None

    @property
    def model(self) -> str:
        return self.name

    def options(self) -> dict:
        """The law's options as a plain dict (what the fingerprint and attrs record)."""
        return {spec.name: getattr(self, spec.name) for spec in fields(self)}

    def kernel_key(self) -> str:
        """Which compiled kernel the law needs: laws that differ only in values share one."""
        return self.name

    def kernel_parameters(
        self, drillstring: DrillString, dt: float
    ) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError

    def stationary(
        self, drillstring: DrillString, rotation_speed: float, feed_velocity: float
    ) -> StationaryDrilling:
        raise NotImplementedError

    def feed_from_weight_on_bit(
        self, drillstring: DrillString, weight_on_bit: float, rotation_speed: float
    ) -> float:
        raise NotImplementedError

    def coupling(self, drillstring: DrillString, ratio: np.ndarray) -> np.ndarray | None:
        """G of the linearisation (P, 2, 2) at V0/Ω0 = ``ratio`` [m/rad], or None."""
        return None


def linear_cutting_coupling(n_blades: int, weight_per_depth, torque_per_depth, ratio):
    """G = n [[w, -w V0/Ω0], [t, -t V0/Ω0]] of cutting forces W_c = w d, T_c = t d.

    About stationary drilling δd = n [δu(t) − δu(t − T) − (V0/Ω0)(δφ(t) − δφ(t − T))]
    (docs/linear_stability.md), so the cutting forces enter the linearised equations as
    G (q(t) − q(t − T)).
    """
    ratio = np.asarray(ratio, dtype=float)
    coupling = np.zeros((ratio.size, 2, 2))
    kw = n_blades * weight_per_depth
    kt = n_blades * torque_per_depth
    coupling[:, 0, 0] = kw
    coupling[:, 0, 1] = -kw * ratio
    coupling[:, 1, 0] = kt
    coupling[:, 1, 1] = -kt * ratio
    return coupling


def inverse_of_eq10(
    drillstring: DrillString, weight_on_bit: float, rotation_speed: float, weight_per_depth: float
) -> float:
    """V0 [m/s] from W0 = C_a V0 + w (2π V0/Ω0) + W_f, for a cutting weight w d."""
    ds = drillstring
    check_real("rotation_speed", rotation_speed, lower=0.0, lower_open=True, unit="rad/s")
    friction_weight = wear_flats(ds).weight
    check_real("weight_on_bit", weight_on_bit, lower=friction_weight, unit="N")
    return (weight_on_bit - friction_weight) / (
        ds.axial_damping + 2.0 * math.pi * weight_per_depth / rotation_speed
    )
