"""The axes of a sweep: the plane it maps and the parameters it varies along.

A map's last two dims are a plane of operating points, its rows and its columns:

- ``grid.plane = omega0_nu`` (the default): the dimensionless plane of reference [15],
  rows ν and columns ω0 (``grid.nu_*``, ``grid.omega0_*``);
- ``grid.plane = wob_rpm``: the driller's plane, rows the weight on bit W0 [kN] and
  columns the rotary speed [rpm] (``grid.weight_on_bit_*``, ``grid.rotary_speed_*``).
  Each point is turned into (Ω0, V0) by the bit-rock law's stationary relation (eq. 10
  inverted, ``BitRockLaw.feed_from_weight_on_bit``): the feed that drills at that
  weight in stationary drilling.

Before them come parameter axes, one per numeric key of ``drillstring``, ``model`` or
``solver`` given under ``axes``: ``+axes.model.crushing_angle=[120,135,150]`` on the
command line (``+``: the key is new to the configuration). The map then holds one plane
per combination of their values, the axes in the order they are given.

An axis's name in the map is its field's name; its unit and long name are the
setting's (``units.py``, the one table of them).
"""

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .laws.base import wear_flats
from .parameters import DrillString
from .units import PLANE_AXES, unit_and_name
from .validation import ParameterError, check_choice, check_integer, check_real

PLANES = ("omega0_nu", "wob_rpm")
PARAMETER_SECTIONS = ("drillstring", "model", "solver")
MAX_AXIS_VALUES = 10_000
RPM = 2.0 * math.pi / 60.0  # rad/s per rpm
KN = 1e3  # N per kN


@dataclass(frozen=True)
class Axis:
    """One dim of a map: its name, its values and what they measure."""

    name: str
    values: np.ndarray
    units: str
    long_name: str
    key: str = ""  # the configuration key it sets, "section.field"; "" for the plane's

    @property
    def size(self) -> int:
        return int(self.values.size)

    def coordinate(self) -> tuple:
        """The axis as an xarray coordinate ``(dim, values, attrs)``."""
        attrs = {"units": self.units, "long_name": self.long_name}
        if self.key:
            attrs["config_key"] = self.key
        return (self.name, self.values, attrs)


def plane_axes(grid: Mapping) -> tuple[Axis, Axis]:
    """The (rows, columns) axes of the ``grid`` section, validated."""
    from .plane import NU_MAX, OMEGA0_RANGE

    plane = check_choice("grid.plane", grid["plane"], PLANES)
    if plane == "omega0_nu":
        bounds = {
            "nu": {"lower": 0.0, "lower_open": True, "upper": NU_MAX},
            "omega0": {"lower": OMEGA0_RANGE[0], "upper": OMEGA0_RANGE[1]},
        }
    else:  # above the wear flats' weight (checked against the drill string later)
        bounds = {
            "weight_on_bit": {"lower": 0.0, "lower_open": True, "upper": 1e5},
            "rotary_speed": {"lower": 0.0, "lower_open": True, "upper": 1e4},
        }
    return tuple(
        Axis(name, _linspace(grid, name, bounds[name], unit), unit, long_name)
        for name, unit, long_name in PLANE_AXES[plane]
    )


def _linspace(grid: Mapping, name: str, bounds: dict, unit: str) -> np.ndarray:
    unit = "" if unit == "1" else unit
    count = check_integer(f"grid.n_{name}", grid[f"n_{name}"], lower=1, upper=100_000)
    low = check_real(f"grid.{name}_min", grid[f"{name}_min"], unit=unit, **bounds)
    high = check_real(f"grid.{name}_max", grid[f"{name}_max"], unit=unit, **bounds)
    if count > 1 and not high > low:
        raise ParameterError(f"grid.{name}_max", high, f"> grid.{name}_min = {low}", unit)
    if count == 1 and high != low:
        raise ParameterError(f"grid.{name}_max", high, f"= grid.{name}_min when n_{name} = 1", unit)
    return np.linspace(low, high, count)


def parameter_axes(axes: Mapping, configured: Mapping[str, Mapping], law_class) -> tuple:
    """The parameter axes of the ``axes`` section, validated against the configuration.

    ``axes`` maps a section to {field: [values]}; ``configured`` maps each section to its
    configured values (which say which fields exist and which are numeric).
    """
    out = []
    for section, fields in (axes or {}).items():
        check_choice("axes", section, PARAMETER_SECTIONS)
        if not isinstance(fields, Mapping) or not fields:
            raise ParameterError(
                f"axes.{section}", fields, f"a mapping of {section} keys to lists of values"
            )
        for name, values in fields.items():
            key = f"{section}.{name}"
            current = configured[section].get(name, None)
            numeric = isinstance(current, int | float) and not isinstance(current, bool)
            if name not in configured[section] or not numeric:
                allowed = sorted(
                    k
                    for k, v in configured[section].items()
                    if isinstance(v, int | float) and not isinstance(v, bool)
                )
                raise ParameterError(
                    f"axes.{key}", values, f"a numeric key of {section}: {allowed}"
                )
            unit, long_name = unit_and_name(key, law_class)
            out.append(
                Axis(name, _values(f"axes.{key}", values, current, unit), unit, long_name, key)
            )
    names = [axis.name for axis in out]
    for name in names:
        if names.count(name) > 1:
            raise ParameterError("axes", name, "each field an axis once")
    return tuple(out)


def describe(key: str, law_class=None) -> tuple[str, str]:
    """(unit, long name) of a configuration key ``section.field`` (``units.UNITS``)."""
    return unit_and_name(key, law_class)


def _values(field: str, values, current, unit: str) -> np.ndarray:
    allowed = f"a list of 1 to {MAX_AXIS_VALUES} increasing numbers"
    if isinstance(values, str | bytes) or not hasattr(values, "__len__"):
        raise ParameterError(field, values, allowed, unit)
    if not 1 <= len(values) <= MAX_AXIS_VALUES:
        raise ParameterError(field, list(values), allowed, unit)
    integer = isinstance(current, int)
    checked = []
    for value in values:
        if integer:
            checked.append(check_integer(field, value, lower=-(2**62), upper=2**62))
        else:
            checked.append(check_real(field, value, unit=unit))
    if any(
        b <= a for a, b in zip(checked[:-1], checked[1:], strict=True)
    ):  # the map's coordinate is sorted
        raise ParameterError(field, list(values), allowed, unit)
    return np.asarray(checked, dtype=np.int64 if integer else np.float64)


def combinations(axes: tuple[Axis, ...]) -> list[dict]:
    """Every combination of the parameter axes' values, in C order: [{key: value}]."""
    if not axes:
        return [{}]
    grids = np.meshgrid(*(np.arange(a.size) for a in axes), indexing="ij")
    return [
        {a.key: a.values[int(g.flat[k])].item() for a, g in zip(axes, grids, strict=True)}
        for k in range(grids[0].size)
    ]


def plane_points(
    rows: Axis, columns: Axis, drillstring: DrillString, law, where="", cells=None
) -> tuple:
    """(ω0, ν) of the plane's points at the flat indices ``cells`` in C order over (rows,
    columns), of every point where None; ``where`` names the slice in an error (its
    axes' values)."""
    from .plane import check_plane_point, to_dimensionless

    if cells is None:
        cells = np.arange(rows.size * columns.size)
    row_values = rows.values[cells // columns.size]
    column_values = columns.values[cells % columns.size]
    if columns.name == "omega0":
        return check_plane_point(column_values, row_values)
    weight = row_values * KN
    rotation_speed = column_values * RPM
    if weight.min() <= wear_flats(drillstring).weight:
        raise ParameterError(
            "grid.weight_on_bit_min",
            float(rows.values.min()),
            f"> the wear flats' weight W_f = {wear_flats(drillstring).weight / KN:.4g} kN "
            f"(below it the bit does not drill){where}",
            "kN",
        )
    try:
        feed = np.array(
            [
                law.feed_from_weight_on_bit(drillstring, float(w), float(s))
                for w, s in zip(weight, rotation_speed, strict=True)
            ]
        )
    except NotImplementedError:
        raise ParameterError(
            "grid.plane",
            "wob_rpm",
            f"omega0_nu for the law {law.name!r}, which has no inverse of eq. 10",
        ) from None
    omega0, nu = to_dimensionless(rotation_speed, feed, drillstring)
    return check_plane_point(np.atleast_1d(omega0), np.atleast_1d(nu))
