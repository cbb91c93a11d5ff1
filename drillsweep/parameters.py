"""Drill-string and bit parameters of the 2-DOF axial-torsional model.

The defaults are Table 1 of the paper (Nandakumar & Wiercigroch 2013, J. Sound Vib.
332:2575, give the same set). Every field carries its SI unit in ``metadata["unit"]``;
the derived quantities of the lumped model are properties.

This module deliberately does not use ``from __future__ import annotations``: the
field types are read at run time to build the Hydra structured config.
"""

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields

from .validation import ParameterError, check_integer, check_known_keys, check_real


def _param(default, unit: str, doc: str, **bounds):
    return field(default=default, metadata={"unit": unit, "doc": doc, "bounds": bounds})


def stationary_delay(n_blades, rotation_speed):
    """t_n0 = 2π/(n Ω0) [s]: the time the bit takes to turn from one blade to the next in
    stationary drilling, the delay of eq. 6 there. ``rotation_speed`` Ω0 [rad/s] is a
    number or an array."""
    return 2.0 * math.pi / (n_blades * rotation_speed)


POSITIVE = {"lower": 0.0, "lower_open": True}
NON_NEGATIVE = {"lower": 0.0}


@dataclass(frozen=True)
class DrillString:
    """Lumped axial-torsional drill string with a PDC drag bit (Table 1 defaults).

    Units are SI throughout: N, m, s, kg, rad, Pa. Damping is given as ratios of critical
    damping of the lumped oscillators, ``C_a = 2 ζ_a √(K_a M)`` and ``C_t = 2 ζ_t √(K_t I)``.
    """

    axial_stiffness: float = _param(
        7.0e5, "N/m", "axial stiffness of the drill pipe K_a", **POSITIVE
    )
    pipe_mass: float = _param(2.8e4, "kg", "mass of the drill pipe M_dp", **NON_NEGATIVE)
    bha_mass: float = _param(2.5e4, "kg", "mass of the bottom-hole assembly M_bha", **POSITIVE)
    torsional_stiffness: float = _param(
        940.0, "N*m/rad", "torsional stiffness of the drill pipe K_t", **POSITIVE
    )
    pipe_inertia: float = _param(
        97.0, "kg*m^2", "polar moment of inertia of the drill pipe I_dp", **NON_NEGATIVE
    )
    bha_inertia: float = _param(
        83.0, "kg*m^2", "polar moment of inertia of the BHA I_bha", **POSITIVE
    )
    pipe_lumping_fraction: float = _param(
        1.0 / 3.0,
        "1",
        "share of the pipe's mass and inertia lumped at the bit: M = M_bha + f M_dp",
        lower=0.0,
        upper=1.0,
    )
    axial_damping_ratio: float = _param(
        0.1, "1", "axial damping ratio ζ_a", lower=0.0, upper=1.0, upper_open=True
    )
    torsional_damping_ratio: float = _param(
        0.1, "1", "torsional damping ratio ζ_t", lower=0.0, upper=1.0, upper_open=True
    )
    bit_radius: float = _param(0.108, "m", "bit radius a", **POSITIVE)
    wear_flat_length: float = _param(
        0.0012, "m", "total length l of the wear flats on all blades", **NON_NEGATIVE
    )
    rock_specific_energy: float = _param(
        60.0e6, "Pa", "intrinsic specific energy of the rock ε", **POSITIVE
    )
    contact_pressure: float = _param(
        60.0e6, "Pa", "maximum contact pressure σ under the wear flats", **NON_NEGATIVE
    )
    friction_coefficient: float = _param(
        0.6, "1", "bit-rock friction coefficient μ", **NON_NEGATIVE
    )
    cutting_inclination: float = _param(
        0.6, "1", "ratio ξ of axial to tangential cutting force", **NON_NEGATIVE
    )
    wear_flat_orientation: float = _param(
        1.0,
        "1",
        "orientation factor γ of the wear flats in T_f = μ γ a W_f / 2 (not in Table 1)",
        **POSITIVE,
    )
    n_blades: int = field(
        default=4, metadata={"unit": "1", "doc": "number of blades n", "bounds": {"lower": 1}}
    )
    reference_velocity: float = _param(
        9.78e-4,
        "m/s",
        "feed velocity at ν = 1, fitted to Table 2 (V0 = ν v_ref)",
        **POSITIVE,
    )

    def __post_init__(self) -> None:
        for spec in fields(self):
            value = getattr(self, spec.name)
            name = f"drillstring.{spec.name}"
            if spec.type is int:
                checked = check_integer(name, value, **spec.metadata["bounds"])
            else:
                checked = check_real(
                    name, value, unit=spec.metadata["unit"], **spec.metadata["bounds"]
                )
            object.__setattr__(self, spec.name, spec.type(checked))

    @classmethod
    def from_mapping(cls, mapping: Mapping[str, object]) -> "DrillString":
        """Build from a plain mapping (a config section), rejecting unknown keys."""
        check_known_keys("drillstring", mapping, (f.name for f in fields(cls)))
        return cls(**dict(mapping))

    def replace(self, **changes: object) -> "DrillString":
        """Return a copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    @staticmethod
    def unit(name: str) -> str:
        """The SI unit of field ``name``."""
        for spec in fields(DrillString):
            if spec.name == name:
                return spec.metadata["unit"]
        raise ParameterError("field", name, "a field of DrillString")

    def stationary_delay(self, rotation_speed):
        """t_n0 = 2π/(n Ω0) [s] of this bit at the rotation speed Ω0 [rad/s]
        (``stationary_delay``)."""
        return stationary_delay(self.n_blades, rotation_speed)

    # ---- lumped model --------------------------------------------------------------
    @property
    def mass(self) -> float:
        """Lumped axial mass M = M_bha + f M_dp [kg]."""
        return self.bha_mass + self.pipe_lumping_fraction * self.pipe_mass

    @property
    def inertia(self) -> float:
        """Lumped polar moment of inertia I = I_bha + f I_dp [kg m^2]."""
        return self.bha_inertia + self.pipe_lumping_fraction * self.pipe_inertia

    @property
    def axial_natural_frequency(self) -> float:
        """ω_a = √(K_a / M) [rad/s]."""
        return math.sqrt(self.axial_stiffness / self.mass)

    @property
    def torsional_natural_frequency(self) -> float:
        """ω_t = √(K_t / I) [rad/s]; the time scale of the dimensionless plane."""
        return math.sqrt(self.torsional_stiffness / self.inertia)

    @property
    def frequency_ratio(self) -> float:
        """β = ω_a / ω_t [1]."""
        return self.axial_natural_frequency / self.torsional_natural_frequency

    @property
    def axial_damping(self) -> float:
        """C_a = 2 ζ_a √(K_a M) [N s/m]."""
        return 2.0 * self.axial_damping_ratio * math.sqrt(self.axial_stiffness * self.mass)

    @property
    def torsional_damping(self) -> float:
        """C_t = 2 ζ_t √(K_t I) [N m s/rad]."""
        return (
            2.0 * self.torsional_damping_ratio * math.sqrt(self.torsional_stiffness * self.inertia)
        )
