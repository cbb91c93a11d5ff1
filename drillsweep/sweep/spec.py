"""The validated sweep: ``SweepSpec``, the physics of every slice, its grid and where it
runs and goes. ``configure.sweep_spec`` makes one from a configuration."""

import dataclasses
import functools
import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..axes import Axis, combinations, plane_points
from ..irregular import StatisticsOptions
from ..units import PLANE_AXES
from .physics import Physics, with_values


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: the physics, its axes, where it runs and where it goes.

    The map's dims are the parameter ``axes`` (outer) and the ``plane`` (rows, columns);
    each combination of the parameter axes' values is a slice of the sweep with a physics
    of its own (``slices``), the configured ``physics`` with those values set. Every
    field but ``solver_factors`` comes from the configuration (``sweep_spec``), whose
    schemas (``config.py``) hold the defaults.
    """

    physics: Physics
    plane: tuple[Axis, Axis]
    axes: tuple[Axis, ...]
    backend: str
    n_jobs: int
    tile_size: int
    address: str | None
    progress: bool
    output_path: Path
    run_root: Path
    config_yaml: str
    check: str  # which labels are checked (checks.CHECK_MODES)
    refine: int  # levels of adaptive refinement of the plane (refine.py); 0: none
    kick_perturbation: float
    amplitude_tolerance: float  # how far a rerun's motion may move (checks.py)
    fraction_tolerance: float
    # (solver option, factor) applied to every slice after its axes' values: the label
    # check's reruns (dt/2, a perturbed kick), whatever the axes set
    # the stick band's stage (irregular.py)
    statistics: StatisticsOptions
    solver_factors: tuple = ()
    # where a spec runs the stage: what its tiles depend on beyond the physics (a digest
    # of the cells it examines and their first labels); "" for a sweep's own runs
    stage: str = ""

    @property
    def dims(self) -> tuple[str, ...]:
        return tuple(axis.name for axis in (*self.axes, *self.plane))

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(axis.size for axis in (*self.axes, *self.plane))

    @property
    def plane_shape(self) -> tuple[int, int]:
        return (self.plane[0].size, self.plane[1].size)

    @property
    def plane_size(self) -> int:
        return self.plane[0].size * self.plane[1].size

    @property
    def n_points(self) -> int:
        return math.prod(self.shape)

    @property
    def plane_name(self) -> str:
        """The plane's name in ``axes.PLANES``: ``omega0_nu`` or ``wob_rpm``."""
        return next(
            name for name, (_, columns) in PLANE_AXES.items() if columns[0] == self.plane[1].name
        )

    @property
    def in_omega0_nu(self) -> bool:
        return self.plane_name == "omega0_nu"

    def slice_part(self, index: int) -> slice:
        """The flat indices of slice ``index``'s points."""
        return slice(index * self.plane_size, (index + 1) * self.plane_size)

    @property
    def omega0(self) -> np.ndarray:
        """The ω0 axis (the ω0–ν plane only)."""
        return self._plane_axis("omega0")

    @property
    def nu(self) -> np.ndarray:
        """The ν axis (the ω0–ν plane only)."""
        return self._plane_axis("nu")

    def _plane_axis(self, name: str) -> np.ndarray:
        if not self.in_omega0_nu:
            raise AttributeError(f"a sweep of the {self.plane[1].name} plane has no {name} axis")
        return self.plane[0 if name == "nu" else 1].values

    @functools.cached_property
    def slices(self) -> tuple[Physics, ...]:
        """The physics of every slice, in C order over the parameter axes."""
        return tuple(with_values(self.physics, values, self.solver_factors)
                     for values in combinations(self.axes))  # fmt: skip

    @functools.cached_property
    def _slice_values(self) -> tuple[dict, ...]:
        return tuple(combinations(self.axes))

    def slice_points(self, index: int, cells=None) -> tuple[np.ndarray, np.ndarray]:
        """(ω0, ν) of slice ``index``'s points at the flat plane indices ``cells`` (every
        point of its plane, in C order, where None), computed from the plane's axes."""
        if self.in_omega0_nu:  # a product of the axes: just the cells asked
            physics = self.slices[index]
            where = _where(self._slice_values[index])
            return plane_points(*self.plane, physics.drillstring, physics.law, where, cells)
        every = self._driller_plane_points(index)
        return every if cells is None else (every[0][cells], every[1][cells])

    def _driller_plane_points(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        """The driller's plane of slice ``index``, computed once: the law's inverse of
        eq. 10 at every point."""
        if index not in self._driller_points:
            physics = self.slices[index]
            where = _where(self._slice_values[index])
            points = plane_points(*self.plane, physics.drillstring, physics.law, where)
            self._driller_points[index] = points
        return self._driller_points[index]

    @functools.cached_property
    def _driller_points(self) -> dict:  # slice -> (ω0, ν)
        return {}

    def points(self, indices) -> tuple[np.ndarray, np.ndarray]:
        """(ω0, ν) of the points at the flat ``indices`` of the sweep (in any order),
        computed slice by slice for just those points: no array of every point is made."""
        indices = np.asarray(indices, dtype=np.int64)
        omega0, nu = np.empty(indices.size), np.empty(indices.size)
        slice_of = indices // self.plane_size
        for index in np.unique(slice_of):
            chosen = slice_of == index
            cells = indices[chosen] - index * self.plane_size
            omega0[chosen], nu[chosen] = self.slice_points(int(index), cells)
        return omega0, nu

    @functools.cached_property
    def fingerprint(self) -> str:
        if self.stage:
            plain = dataclasses.replace(self, stage="").fingerprint
            text = json.dumps([plain, self.stage, dataclasses.asdict(self.statistics)])
            return hashlib.sha256(text.encode()).hexdigest()
        if not self.axes and self.in_omega0_nu:  # as before axes existed: tiles resume
            return self.slices[0].fingerprint(self.omega0, self.nu)
        payload = {
            "plane": [[a.name, [float(x).hex() for x in a.values]] for a in self.plane],
            "axes": [[a.key, [float(x).hex() for x in a.values]] for a in self.axes],
            "slices": [
                physics.fingerprint(*self.slice_points(k)) for k, physics in enumerate(self.slices)
            ],
        }
        return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()

    @property
    def run_dir(self) -> Path:
        return self.run_root / f"{self.physics.law.model}-{self.fingerprint[:12]}"


def _where(values: dict) -> str:
    return "".join(f", at {key} = {value}" for key, value in values.items())
