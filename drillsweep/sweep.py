"""The sweep scheduler: tiles of a sweep's points on process workers, resumable.

A sweep is validated whole before any simulation starts (``sweep_spec``). Its points
are the plane of ``grid`` (ω0–ν, or the driller's weight on bit × rpm) for every
combination of the values of its parameter axes (``axes``; ``axes.py``), each such slice
with a physics of its own. The points of each slice are dealt into tiles round-robin
(tile k holds points k, k + T, k + 2T, … of the flattened slice), so that every tile
mixes cheap stable points, which stop early, with costly unstable ones, and both
workers stay busy to the end. The tiles run where ``parallel`` says (``executors.py``:
loky's process pools, or Dask through joblib); each is saved atomically in the run's
directory as soon as it returns, and a rerun of the same configuration computes only
the points no saved tile holds. The run directory is named by a fingerprint of
everything that determines the results (drill string, bit-rock law, solver, grid and
axes, and the source of the numerics), so tiles of different configurations or kernel
versions never mix.
"""

import contextlib
import dataclasses
import functools
import hashlib
import json
import math
import os
import signal
import sys
import tempfile
import threading
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf

from ._version import __version__
from .axes import Axis, combinations, parameter_axes, plane_axes, plane_points
from .checks import (
    CHECK_MODES,
    CHECKED_BAND,
    DETERMINED,
    INFERRED,
    PRESUMED,
    REASON_CODES,
    UNDETERMINED,
    candidates,
    determination,
    statistical_determination,
)
from .config import check_settings, drillstring_from_config, section
from .executors import WorkersDied, run_unordered
from .irregular import (
    IRREGULAR,
    N_STAGE,
    STAGE_FIELDS,
    StatisticsOptions,
    run_cells,
    settled_by_first_run,
)
from .labels import FAILED, STATIONARY
from .laws import BitRockLaw, make_law
from .numerics.cache import PACKAGE_DIGEST
from .numerics.layout import M_STEPS
from .outputs import LABEL_NAMES, N_METRICS
from .parameters import DrillString
from .plane import to_dimensional
from .solver import Simulator, SolverOptions
from .storage import NOT_PHYSICS, UNKNOWN_HOST, flatten, load_tiles, save_tile
from .units import PLANE_AXES
from .validation import ParameterError, check_choice, check_integer, check_real

BACKENDS = ("loky", "dask")
# solver options that only the labels read: not part of the fingerprint
CLASSIFICATION_OPTIONS = ("stationary_tolerance", "bounce_tolerance", "decay_rate", "decay_ceiling")


def _law_source_digest(law: BitRockLaw) -> str:
    """Digest of the module that defines ``law`` (a law from outside the package)."""
    import inspect

    try:
        return hashlib.sha256(inspect.getsource(inspect.getmodule(type(law))).encode()).hexdigest()
    except (OSError, TypeError):
        return "unknown"


# the digest of the numerics' sources, the one the compiled kernels are cached by
# (taken once, at import: the code this process runs). It is part of every fingerprint,
# so that a change of the numerics gives new run directories and tiles computed by an
# older kernel are never resumed into a map of a newer one. The label rules (labels.py)
# are not part of it: labels are decided from the stored metrics when a map is built,
# so a change of a rule relabels saved tiles
NUMERICS_DIGEST = PACKAGE_DIGEST


@dataclass(frozen=True)
class Physics:
    """Everything that determines a point's result."""

    drillstring: DrillString
    law: BitRockLaw
    solver: SolverOptions

    def fingerprint(self, omega0: np.ndarray, nu: np.ndarray) -> str:
        """SHA-256 of the physics and the grid, in canonical JSON."""
        solver = dataclasses.asdict(self.solver)
        for name in CLASSIFICATION_OPTIONS:
            solver.pop(name)
        payload = {
            "drillstring": dataclasses.asdict(self.drillstring),
            "law": {"name": self.law.name, **self.law.options()},
            "solver": solver,
            "omega0": [float(x).hex() for x in omega0],
            "nu": [float(x).hex() for x in nu],
            "kernel_metrics": N_METRICS,
            "numerics": NUMERICS_DIGEST,
        }
        if not type(self.law).__module__.startswith("drillsweep."):
            payload["law_source"] = _law_source_digest(self.law)
        text = json.dumps(payload, sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()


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
        return tuple(_with_values(self.physics, values, self.solver_factors)
                     for values in combinations(self.axes))  # fmt: skip

    @functools.cached_property
    def _points(self) -> tuple[np.ndarray, np.ndarray]:
        points = [
            plane_points(*self.plane, p.drillstring, p.law, _where(values))
            for p, values in zip(self.slices, combinations(self.axes), strict=True)
        ]
        omega0, nu = zip(*points, strict=True)
        return np.concatenate(omega0), np.concatenate(nu)

    def slice_points(self, index: int) -> tuple[np.ndarray, np.ndarray]:
        """(ω0, ν) of every point of slice ``index``, flat in C order over the plane."""
        part = self.slice_part(index)
        return self._points[0][part], self._points[1][part]

    def flat_points(self) -> tuple[np.ndarray, np.ndarray]:
        """(ω0, ν) of every point of the sweep in C order over its dims."""
        return self._points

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


def _with_values(physics: Physics, values: dict, solver_factors=()) -> Physics:
    """``physics`` with the configuration keys of ``values`` set ({"model.n_rows": 7})."""
    sections = {"drillstring": {}, "model": {}, "solver": {}}
    for key, value in values.items():
        section_name, name = key.split(".", 1)
        sections[section_name][name] = value
    drillstring, law, solver = physics.drillstring, physics.law, physics.solver
    if sections["drillstring"]:
        drillstring = DrillString.from_mapping(
            {**dataclasses.asdict(drillstring), **sections["drillstring"]}
        )
    if sections["model"]:
        law = make_law(law.name, **{**law.options(), **sections["model"]})
    if sections["solver"]:
        solver = SolverOptions(**{**dataclasses.asdict(solver), **sections["solver"]})
    for name, factor in solver_factors:
        solver = dataclasses.replace(solver, **{name: getattr(solver, name) * factor})
    return Physics(drillstring, law, solver)


# solver options that only some settings read: (option, read only where, predicate)
_SURFACE = ("solver.depth_of_cut = surface", lambda s: s.depth_of_cut == "surface")
_IMPLICIT = ("solver.integrator = linear_acceleration", lambda s: s.integrator != "rk4")
_EARLY = ("solver.early_stop = true", lambda s: s.early_stop)
_SETTLE = (
    "solver.early_stop and solver.settle_stop are true",
    lambda s: s.early_stop and s.settle_stop,
)
_READ_ONLY_WHERE = (
    ("surface_nodes_per_step", *_SURFACE),
    ("iteration_tolerance", *_IMPLICIT),
    ("max_iterations", *_IMPLICIT),
    ("early_stop_tolerance", *_EARLY),
    ("check_interval", *_EARLY),
    ("settle_stop", *_EARLY),
    ("settle_tolerance", *_SETTLE),
    ("settle_fraction_tolerance", *_SETTLE),
    ("settle_checks", *_SETTLE),
    ("coarse_steps", *_IMPLICIT),
    ("coarse_method", "solver.coarse_steps > 1", lambda s: s.coarse_steps > 1),
    (
        "coarse_after_events",
        "solver.coarse_method = rk4 and solver.coarse_steps > 1",
        lambda s: s.coarse_steps > 1 and s.coarse_method == "rk4",
    ),
)


def _warn_of_ignored_settings(slices) -> None:
    """Warn, once each, of a solver option set away from its default where nothing reads
    it, in any of ``slices`` (every slice's physics)."""
    default = SolverOptions()
    messages = {}
    for physics in slices:
        solver = physics.solver
        if (
            solver.coarse_steps > 1
            and solver.coarse_method == "linear_acceleration"
            and physics.law.parts.STEP_AVERAGED
        ):
            messages[
                f"solver.coarse_steps = {solver.coarse_steps} is ignored for model "
                f"{physics.law.name}: its forces are averaged over the angle a step turns, "
                "so it takes steps of dt only with solver.coarse_method = "
                "linear_acceleration (rk4 takes its coarse steps; docs/model.md)"
            ] = None
        for name, where, read in _READ_ONLY_WHERE:
            if getattr(solver, name) != getattr(default, name) and not read(solver):
                value = getattr(solver, name)
                messages[f"solver.{name} = {value!r} is ignored: it is read only where {where}"] = (
                    None
                )
    for message in messages:
        warnings.warn(message, stacklevel=3)


def sweep_spec(cfg: DictConfig) -> SweepSpec:
    """Validate a composed config whole and turn it into a ``SweepSpec``."""
    check_settings(cfg)  # a key added with + that is not a setting
    drillstring = drillstring_from_config(cfg.drillstring)
    model = section(cfg, "model")
    law = make_law(model.pop("name"), **model)
    solver = SolverOptions(**section(cfg, "solver"))
    grid = section(cfg, "grid")
    plane = plane_axes(grid)
    refine = check_integer("grid.refine", grid["refine"], lower=0, upper=16)
    configured = {"drillstring": section(cfg, "drillstring"), "model": model}
    configured["solver"] = section(cfg, "solver")
    axes = parameter_axes(section(cfg, "axes"), configured, type(law))
    parallel = section(cfg, "parallel")
    check_choice("parallel.backend", parallel["backend"], BACKENDS)
    if parallel["backend"] == "loky":
        cores = os.cpu_count() or 1
        n_jobs = check_integer("parallel.n_jobs", parallel["n_jobs"], lower=1, upper=cores)
        if parallel["address"]:
            raise ParameterError(
                "parallel.address", parallel["address"], "unset unless parallel.backend = dask"
            )
    else:
        n_jobs = check_integer("parallel.n_jobs", parallel["n_jobs"], lower=1, upper=1024)
    tile_size = check_integer("parallel.tile_size", parallel["tile_size"], lower=1)
    output = section(cfg, "output")
    check_output_path("output.path", output["path"], bool(output["overwrite"]))
    checking = section(cfg, "check")
    check_mode = check_choice("check.labels", checking["labels"], CHECK_MODES)
    perturbation = check_real(
        "check.kick_perturbation",
        checking["kick_perturbation"],
        lower=0.0,
        upper=1e-3,
        lower_open=True,
    )
    amplitude_tolerance = check_real(
        "check.amplitude_tolerance", checking["amplitude_tolerance"], lower=0.0, upper=1.0
    )
    fraction_tolerance = check_real(
        "check.fraction_tolerance", checking["fraction_tolerance"], lower=0.0, upper=1.0
    )
    spec = SweepSpec(
        physics=Physics(drillstring, law, solver),
        plane=plane,
        axes=axes,
        backend=parallel["backend"],
        n_jobs=n_jobs,
        tile_size=tile_size,
        address=parallel["address"],
        progress=bool(parallel["progress"]),
        output_path=Path(output["path"]),
        run_root=Path(output["run_dir"]),
        config_yaml=OmegaConf.to_yaml(cfg, resolve=True),
        check=check_mode,
        kick_perturbation=perturbation,
        amplitude_tolerance=amplitude_tolerance,
        fraction_tolerance=fraction_tolerance,
        refine=refine,
        statistics=StatisticsOptions(**section(cfg, "statistics")),
    )
    _check_slices(spec, n_jobs if parallel["backend"] == "loky" else 1)
    _warn_of_ignored_settings(spec.slices)
    return spec


def _check_slices(spec: SweepSpec, workers: int) -> None:
    """Every slice's physics and points valid, its buffers within memory, before any work."""
    solvers = {}
    for index, physics in enumerate(spec.slices):
        omega0, nu = spec.slice_points(index)
        physics.solver.check_point(omega0, nu, physics.drillstring)
        solvers[physics.solver] = None
    for solver in solvers:
        solver.check_memory(workers)
        if spec.check != "off":  # the recheck at dt/2 keeps twice the buffers
            dataclasses.replace(solver, dt=solver.dt / 2).check_memory(workers)


def check_output_path(field: str, path, overwrite: bool) -> Path:
    """Raise unless ``path`` names a file a map can be written to without losing anything.

    An existing file is replaced only if it is a drillsweep map, or ``overwrite`` is set.
    """
    if not isinstance(path, str) or not path.strip():
        raise ParameterError(field, path, "a file path ending in .nc")
    target = Path(path)
    if target.suffix != ".nc":
        raise ParameterError(field, path, "a file path ending in .nc")
    if target.is_dir():
        raise ParameterError(field, path, "a file path ending in .nc, not a directory")
    if target.exists() and not overwrite and not _is_drillsweep_map(target):
        raise ParameterError(
            field,
            path,
            "a new file or a drillsweep map (this file is neither; set output.overwrite=true "
            "to replace it)",
        )
    return target


def _is_drillsweep_map(path: Path) -> bool:
    try:
        import netCDF4

        with netCDF4.Dataset(path) as data:
            return str(getattr(data, "title", "")).startswith("drillsweep stability map")
    except (OSError, RuntimeError, ValueError):
        return False


def plan_tiles(todo: np.ndarray, tile_size: int, n_jobs: int = 1) -> list[np.ndarray]:
    """Deal the flat indices ``todo`` round-robin into tiles of at most ``tile_size``.

    The number of tiles is a multiple of the number of workers and at least four per
    worker when there are enough points, so that the workers finish together and the
    last round of tiles is short against the whole sweep.
    """
    if todo.size == 0:
        return []
    n_tiles = max(math.ceil(todo.size / tile_size), 4 * n_jobs)
    n_tiles = min(todo.size, n_jobs * math.ceil(n_tiles / n_jobs))
    return [todo[k::n_tiles] for k in range(n_tiles)]


def plan_slice_tiles(todo: np.ndarray, plane_size: int, tile_size: int, n_jobs: int = 1):
    """``plan_tiles`` for each slice of the sweep: no tile mixes two slices' physics."""
    slice_of = todo // plane_size
    return [
        tile
        for index in np.unique(slice_of)
        for tile in plan_tiles(todo[slice_of == index], tile_size, n_jobs)
    ]


def compute_host() -> str:
    """The processor the kernel is compiled for in this process, and the compiler.

    The kernel lets the compiler fuse multiplications and additions (docs/model.md),
    and which it fuses depends on both: results computed by two of them agree to
    rounding, not bit for bit. Each tile records it, and the map lists every one.
    """
    import llvmlite
    import numba
    from numba.core.registry import cpu_target

    # what numba compiles for (and keys its own cache by): the target triple, the CPU's
    # name and its features; a virtual machine can hide features (FMA, AVX-512) behind
    # the same name, so a digest of them is part of the host
    triple, cpu, features = cpu_target.target_context.codegen().magic_tuple()
    digest = hashlib.sha256(features.encode()).hexdigest()[:8]
    return (
        f"{cpu} {triple} features {digest}, numba {numba.__version__} "
        f"(llvmlite {llvmlite.__version__})"
    )


def run_tile(physics: Physics, omega0: np.ndarray, nu: np.ndarray, indices: np.ndarray):
    """Simulate the points (ω0, ν) of one tile, whose flat indices in the grid are
    ``indices``.

    Returns (indices, statuses, metrics, seconds, host). Runs in a worker process. A
    numerical failure is a point's status, never an exception; the labels are decided
    from the metrics when the map is built. ``seconds`` is the time spent inside the
    compiled kernel, for the share of time the sweep spends outside it; ``host`` is the
    worker's ``compute_host()``.
    """
    simulator = Simulator(physics.drillstring, physics.law, physics.solver)
    statuses, metrics = simulator.run_many(omega0, nu)
    return indices, statuses, metrics, simulator.kernel_seconds, compute_host()


def stage_tile(physics: Physics, omega0, nu, indices, *, options, first_labels, examine):
    """The stick band's stage (``irregular.run_cells``) on one tile, in ``run_tile``'s
    format: (indices, statuses, the stage's fields (P, N_STAGE), seconds, host);
    ``first_labels`` and ``examine`` are the grid's (flat)."""
    statuses, values, seconds = run_cells(
        physics, options, omega0, nu, first_labels[indices], examine[indices]
    )
    return indices, statuses, values, seconds, compute_host()


def _announce(message: str) -> None:
    print(f"drillsweep: {message} ...", file=sys.stderr, flush=True)


def prepare_kernel(physics: Physics, announce=None) -> float:
    """Load or compile the kernel once here, before the workers start.

    The workers then load it from numba's cache instead of each compiling the same
    code at once. Returns the seconds it took.
    """
    simulator = Simulator(physics.drillstring, physics.law, physics.solver)
    simulator.compile(announce)
    return simulator.compile_seconds


@dataclass
class SweepSummary:
    """What a sweep did: points computed now and reused from saved tiles, time, labels."""

    computed_points: int
    reused_points: int
    computed_tiles: int
    wall_seconds: float
    kernel_seconds: float  # summed over workers
    label_counts: dict
    inferred_points: int = 0  # labelled by adaptive refinement without a run
    computed_steps: int | None = 0  # time steps of the points computed (None: not counted)
    workers: int | None = None  # local worker processes (None: a Dask cluster's)
    reruns: tuple = ()  # (name, SweepSummary) of each rerun of the label check

    @property
    def kernel_share(self) -> float | None:
        """The share of the local workers' time spent in the kernel."""
        if not self.workers or self.wall_seconds <= 0:
            return None
        return self.kernel_seconds / (self.workers * self.wall_seconds)

    def _cost(self) -> str:
        share = self.kernel_share
        kernel = f", {share:.0%} of the workers' time in the kernel" if share is not None else ""
        steps = f"{self.computed_steps:.3g} steps in " if self.computed_steps is not None else ""
        return f"{steps}{self.wall_seconds:.1f} s{kernel}"

    def __str__(self) -> str:
        counts = ", ".join(f"{name} {count}" for name, count in self.label_counts.items())
        rate = self.computed_points / self.wall_seconds if self.wall_seconds > 0 else 0.0
        inferred = (
            f", {self.inferred_points} inferred by refinement" if self.inferred_points else ""
        )
        reruns = "".join(
            f"; label check, {name}: {rerun.computed_points} points computed "
            f"({rerun._cost()}), {rerun.reused_points} reused"
            for name, rerun in self.reruns
        )
        return (
            f"{self.computed_points} points computed ({rate:.1f} points/s, "
            f"{self.computed_tiles} tiles, {self._cost()}), {self.reused_points} reused "
            f"from saved tiles{inferred}; labels: {counts}{reruns}"
        )


DASK_CONNECT_SECONDS = 10  # how long to wait for a Dask scheduler before refusing it


def _connect(address: str):
    """A Dask client of the scheduler at ``address``, or a ParameterError naming it."""
    from dask.distributed import Client

    try:
        return Client(address, timeout=f"{DASK_CONNECT_SECONDS}s")
    except Exception as error:  # noqa: BLE001 - whatever answers there, it is no scheduler
        raise ParameterError(
            "parallel.address",
            address,
            f"the address of a running Dask scheduler (none answered within "
            f"{DASK_CONNECT_SECONDS} s: {type(error).__name__})",
        ) from None


@contextlib.contextmanager
def _client(spec: SweepSpec):
    """The Dask client of a ``dask`` sweep (its scheduler, or a LocalCluster), else None."""
    if spec.backend != "dask":
        yield None
        return
    import logging

    from dask.distributed import Client, LocalCluster

    # distributed's INFO lines (workers starting and stopping) bury the summary
    logging.getLogger("distributed").setLevel(logging.WARNING)
    if spec.address:
        client = _connect(spec.address)
    else:
        cluster = LocalCluster(
            n_workers=spec.n_jobs, threads_per_worker=1, processes=True, dashboard_address=None
        )
        client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        if not spec.address:
            cluster.close()


class SweepError(RuntimeError):
    """A sweep could not go on (no space left, workers dying again and again, ...)."""


MAX_ATTEMPTS = 3  # runs of one tile whose workers die, before giving up


def _check_writable(field: str, directory: Path) -> None:
    """Raise a ParameterError now if files cannot be created in ``directory``."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=directory, prefix=".drillsweep-probe-"):
            pass
    except OSError as error:
        raise ParameterError(field, str(directory), f"a writable directory ({error})") from None


def _previous_configurations(spec: SweepSpec) -> list[str]:
    """Messages on earlier run directories of this output that used other settings."""
    import yaml

    mine = {
        k: v
        for k, v in flatten(yaml.safe_load(spec.config_yaml) or {}).items()
        if not k.startswith(NOT_PHYSICS)
    }
    messages = []
    for other in sorted(spec.run_root.glob(f"{spec.physics.law.model}-*/config.yaml")):
        if other.parent == spec.run_dir:
            continue
        theirs = flatten(yaml.safe_load(other.read_text()) or {})
        if theirs.get("output.path") != str(spec.output_path):
            continue
        theirs = {k: v for k, v in theirs.items() if not k.startswith(NOT_PHYSICS)}
        changed = [
            f"{key}: {theirs.get(key)!r} -> {mine.get(key)!r}"
            for key in sorted(set(mine) | set(theirs))
            if mine.get(key) != theirs.get(key)
        ]
        if changed:
            messages.append(
                f"{other.parent} holds tiles of {spec.output_path} computed with other "
                f"settings ({'; '.join(changed)}); they are not mixed into this run"
            )
        else:
            messages.append(
                f"{other.parent} holds tiles of {spec.output_path} with these settings "
                "but computed by another version of the numerics code; they are not "
                "mixed into this run"
            )
    return messages


@contextlib.contextmanager
def terminate_as_interrupt():
    """Turn SIGTERM into KeyboardInterrupt, so that every cleanup runs as on Ctrl-C.

    A process killed by SIGTERM's default action runs no exit hooks: loky's workers
    would outlive it (idle, holding its stdout and stderr) and a map being written
    would leave its temporary file. The command line holds this for its whole run,
    ``execute`` for the part that has workers.
    """

    def handler(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def execute(
    spec: SweepSpec,
    *,
    on_tile: Callable[[int], None] | None = None,
    task: Callable = run_tile,
    only: np.ndarray | None = None,
    saved: dict | None = None,
    n_values: int = N_METRICS,
) -> tuple[dict, SweepSummary]:
    """Compute every point of the grid that no saved tile holds; return all results.

    ``only`` (flat indices) restricts the work to those points (the others stay not
    done). ``saved``: the merged tiles of an earlier call on the same spec, updated in
    place, instead of reading every tile again (adaptive refinement calls this once per
    round). ``on_tile(n_done)`` is called in the parent after each tile is saved, and
    ``task`` replaces ``run_tile`` (both for tests that inject faults). Each tile is saved
    as it finishes; a worker that dies mid-tile loses only that tile, which runs again,
    up to ``MAX_ATTEMPTS`` times (``executors.py``). ``n_values``: the values a task
    returns per point, the kernel's metrics but for the stick band's stage (irregular.py).
    """

    start = time.perf_counter()
    _prepare_run_dir(spec)
    if saved is None:
        saved = load_tiles(spec.run_dir, spec.fingerprint, spec.n_points, n_values)
    wanted = np.ones(spec.n_points, bool)
    if only is not None:
        wanted[:] = False
        wanted[only] = True
    initially_done = int((saved["done"] & wanted).sum())
    if not saved["done"][wanted].all():
        for physics in dict.fromkeys(spec.slices):  # each kernel the slices need, once
            prepare_kernel(physics, announce=_announce if spec.progress else None)
    todo = np.flatnonzero(~saved["done"] & wanted)
    computed_tiles, kernel_seconds = _run_tiles(
        spec, todo, saved, task, on_tile, total=int(wanted.sum()), initial=initially_done
    )
    _warn_of_mixed_hosts(spec, saved)
    from .maps import label_points

    computed = todo[saved["done"][todo]]
    runs = n_values == N_METRICS  # a sweep's runs, not the stage's values
    summary = SweepSummary(
        computed_points=int(wanted.sum() - initially_done),
        reused_points=initially_done,
        computed_tiles=computed_tiles,
        wall_seconds=time.perf_counter() - start,
        kernel_seconds=kernel_seconds,
        label_counts=label_counts(label_points(spec, saved)) if runs else {},
        # the stage's values count no steps: its runs are of several kinds and lengths
        computed_steps=int(np.nansum(saved["metrics"][computed, M_STEPS])) if runs else None,
        workers=spec.n_jobs if spec.backend == "loky" else None,
    )
    return saved, summary


def _prepare_run_dir(spec: SweepSpec) -> None:
    """Refuse unwritable outputs and an unanswering Dask scheduler before any work, warn
    of earlier run directories of this output, and write the configuration beside the
    tiles."""
    _check_writable("output.run_dir", spec.run_dir)
    _check_writable("output.path", spec.output_path.parent)
    if spec.backend == "dask" and spec.address:
        _connect(spec.address).close()  # refused now, before any work, if nothing answers
    for message in _previous_configurations(spec):
        warnings.warn(message, stacklevel=3)  # at the caller of ``execute``
    (spec.run_dir / "config.yaml").write_text(spec.config_yaml)


def _phase(spec: SweepSpec) -> str:
    """What a run of tiles is, for its progress bar: the sweep's first runs, a rerun of
    the label check (tiles under run_dir/check-*), or the stick band's stage."""
    if spec.stage:
        return "stick band"
    if spec.run_root.name.startswith("check-"):
        return f"label check, {spec.run_root.name.removeprefix('check-').replace('-', ' ')}"
    return "sweep"


def _run_tiles(spec: SweepSpec, todo, saved: dict, task, on_tile, *, total: int, initial: int):
    """Run the points ``todo`` in tiles, saving each tile and merging it into ``saved``
    as it returns; (tiles computed, seconds in the kernel summed over the workers).

    ``total`` and ``initial`` are the progress bar's points wanted and done before.
    """
    from tqdm import tqdm

    omega0, nu = spec.flat_points()
    bar = tqdm(
        total=total,
        initial=initial,
        unit="pt",
        desc=f"{spec.physics.law.model} {_phase(spec)}",
        disable=not spec.progress,
        smoothing=0.1,
    )
    tiles = plan_slice_tiles(todo, spec.plane_size, spec.tile_size, spec.n_jobs)
    calls = [
        (task, (spec.slices[tile[0] // spec.plane_size], omega0[tile], nu[tile], tile))
        for tile in tiles
    ]
    computed_tiles = 0
    kernel_seconds = 0.0
    try:
        with (
            terminate_as_interrupt(),
            _client(spec) as client,
            contextlib.closing(
                run_unordered(
                    calls,
                    backend=spec.backend,
                    n_jobs=spec.n_jobs,
                    client=client,
                    max_attempts=MAX_ATTEMPTS,
                )
            ) as results,
        ):
            for _, result in results:
                size, seconds = _merge_tile(spec, saved, result)
                computed_tiles += 1
                kernel_seconds += seconds
                bar.update(size)
                if on_tile is not None:
                    on_tile(computed_tiles)
    except WorkersDied as error:
        raise SweepError(
            f"{error}; {int(saved['done'].sum())} of {spec.n_points} points are saved "
            f"in {spec.run_dir}; run the same command again to resume"
        ) from error
    finally:
        bar.close()
    return computed_tiles, kernel_seconds


def _merge_tile(spec: SweepSpec, saved: dict, result) -> tuple[int, float]:
    """Save a tile a worker returned and merge it into ``saved``; (points, kernel seconds)."""
    if len(result) != 5:
        raise SweepError(
            "a worker returned a tile in another format: it runs "
            "another version of drillsweep than this process "
            f"({__version__}); give every worker the same one"
        )
    indices, statuses, metrics, seconds, host = result
    _save(spec, indices, statuses, metrics, host)
    saved["hosts"][indices] = host
    saved["statuses"][indices] = statuses
    saved["metrics"][indices] = metrics
    saved["done"][indices] = True
    return indices.size, seconds


def label_counts(labels: np.ndarray) -> dict:
    """How many points carry each label, by name."""
    counts = np.bincount(labels.astype(np.int64), minlength=len(LABEL_NAMES))
    return {name: int(c) for name, c in zip(LABEL_NAMES, counts, strict=True)}


def _warn_of_mixed_hosts(spec: SweepSpec, saved: dict) -> None:
    hosts = saved["hosts"][saved["done"]]
    known = sorted(set(hosts) - {UNKNOWN_HOST})
    if len(known) > 1:
        warnings.warn(
            f"the tiles of {spec.output_path} were computed on {len(known)} kinds of "
            f"processor or compiler ({'; '.join(known)}): their results agree to rounding, "
            "not bit for bit, and labels in the band where coexisting motions compete "
            "(omega0 < 2) can differ between them (docs/model.md)",
            stacklevel=3,
        )
    unknown = int(np.count_nonzero(hosts == UNKNOWN_HOST))
    if unknown:
        warnings.warn(
            f"{unknown} points of {spec.output_path} come from tiles saved before tiles "
            "recorded their compute host; the map lists them as 'unknown'",
            stacklevel=3,
        )


def _save(spec: SweepSpec, indices, statuses, metrics, host) -> None:
    try:
        save_tile(spec.run_dir, spec.fingerprint, indices, statuses, metrics, host)
    except OSError as error:
        raise SweepError(
            f"cannot save a finished tile in {spec.run_dir}: {error}. Every tile saved "
            "before is intact; free the space (or fix the directory) and run the same "
            "command again to resume"
        ) from error


def run(cfg: DictConfig, *, on_tile: Callable[[int], None] | None = None, spec=None):
    """Validate, compute (resuming from saved tiles), and write the map; return it.

    ``spec`` is ``sweep_spec(cfg)`` where the caller validated it already.
    """
    from .maps import build_map
    from .storage import write_dataset

    spec = spec or sweep_spec(cfg)
    if spec.refine:
        merged, summary, labels, simulated = execute_refined(spec, on_tile=on_tile)
        determined, reruns, stage = check_labels(spec, merged, labels, simulated)
        stability_map = build_map(spec, merged, determined, labels, simulated, stage)
    else:
        merged, summary = execute(spec, on_tile=on_tile)
        determined, reruns, stage = check_labels(spec, merged)
        stability_map = build_map(spec, merged, determined, stage=stage)
    summary = dataclasses.replace(summary, reruns=reruns)
    try:
        write_dataset(stability_map, spec.output_path)
    except OSError as error:
        raise SweepError(
            f"cannot write the map {spec.output_path}: {error}. All points are saved in "
            f"{spec.run_dir}; fix the cause and run the same command again (nothing is "
            "recomputed)"
        ) from error
    return stability_map, summary, spec


def execute_refined(spec: SweepSpec, *, on_tile: Callable[[int], None] | None = None):
    """``execute`` for ``grid.refine = K``: simulate the cells ``refine.refine`` asks for.

    Returns the merged tile arrays, a summary over all rounds, the labels of every cell
    (P,) (simulated or inferred) and the mask (P,) of the simulated ones.
    """
    from .maps import label_points
    from .refine import refine

    start = time.perf_counter()
    rounds = []

    def compute(flat):
        saved, summary = execute(
            spec, on_tile=on_tile, only=flat, saved=rounds[-1][0] if rounds else None
        )
        rounds.append((saved, summary))
        return label_points(spec, saved)[flat]

    n_slices = spec.n_points // spec.plane_size
    labels, simulated = refine(n_slices, spec.plane_shape, spec.refine, compute)
    labels, simulated = labels.ravel(), simulated.ravel()
    merged = rounds[-1][0]
    # points that saved tiles hold beyond those refinement asked for (a full sweep of the
    # same grid, another K): their runs exist, so they are simulated, with their labels
    held = merged["done"] & ~simulated
    if held.any():
        labels[held] = label_points(spec, merged)[held]
        simulated = simulated | held
    summary = SweepSummary(
        computed_points=sum(r[1].computed_points for r in rounds),
        reused_points=sum(r[1].reused_points for r in rounds),
        computed_tiles=sum(r[1].computed_tiles for r in rounds),
        wall_seconds=time.perf_counter() - start,
        kernel_seconds=sum(r[1].kernel_seconds for r in rounds),
        label_counts=label_counts(labels),
        inferred_points=int((~simulated).sum()),
        computed_steps=sum(r[1].computed_steps for r in rounds),
        workers=rounds[0][1].workers if rounds else None,
    )
    return merged, summary, labels, simulated


def check_specs(spec: SweepSpec) -> tuple[SweepSpec, SweepSpec]:
    """The sweeps that recheck labels: the step halved, and the kick perturbed.

    Each keeps its tiles in a folder of its own under the run directory's root, so that
    it resumes as any sweep and is never mixed with the first runs.
    """
    half = ("dt", 0.5)
    kicked = ("kick", 1.0 + spec.kick_perturbation)
    return tuple(
        dataclasses.replace(
            spec,
            solver_factors=(*spec.solver_factors, factor),
            run_root=spec.run_root / folder,
        )
        for factor, folder in ((half, "check-half-step"), (kicked, "check-kick"))
    )


def check_labels(spec: SweepSpec, merged: dict, labels=None, simulated=None):
    """The ``determined`` codes of the grid (``checks.py``), or None when not checked, and
    the (name, SweepSummary) of each rerun.

    ``labels`` (P,): every cell's label where some were inferred (``execute_refined``),
    whose ``simulated`` mask (P,) limits the check to the simulated cells; an inferred
    cell gets the code ``INFERRED``.
    """
    if spec.check == "off":
        return None, (), None
    from .maps import label_points

    if labels is None:
        labels = label_points(spec, merged)
    if spec.check == "all":
        checked = np.arange(spec.n_points)
    else:  # the rule looks at each slice's plane on its own
        picked = []
        for index, physics in enumerate(spec.slices):
            part = spec.slice_part(index)
            omega0, nu = spec.slice_points(index)
            rotation_speed, _ = to_dimensional(omega0, nu, physics.drillstring)
            rule = candidates(
                labels[part],
                merged["metrics"][part],
                spec.plane_shape,
                rotation_speed,
                physics.solver.stationary_tolerance,
                physics.solver.decay_ceiling,
                omega0,
            )
            picked.append(rule + part.start)
        checked = np.concatenate(picked)
    if simulated is not None:
        checked = checked[simulated[checked]]
    stage = stick_band_stage(spec, merged, labels, simulated)
    if stage is not None:  # the irregular cells are decided by their statistics
        checked = checked[~stage.irregular[checked]]
    half_step, kicked = check_specs(spec)
    # a cell is determined only if every rerun keeps its motion, so a cell that one
    # rerun finds undetermined needs no other: the kicked rerun (steps of dt) goes first,
    # and the rerun at dt/2, which costs twice as many steps, takes only the cells it
    # leaves determined. The codes are those of both reruns of every checked cell; on
    # the Fig. 5 maps the dt/2 rerun is spared 22 % (original) and 16 % (improved) of its
    # steps
    codes = np.full(spec.n_points, PRESUMED, dtype=np.int8)  # what no rerun reaches
    remaining, reran, reruns = checked, [0, 0], []
    for k, recheck in enumerate((kicked, half_step)):
        if remaining.size == 0:  # nothing (left) to rerun: no sweep, no folder of its own
            break
        saved, rerun = execute(recheck, only=remaining)
        reruns.append((("kick changed", "dt/2")[k], rerun))
        reran[k] = remaining.size
        found = determination(
            labels,
            [label_points(recheck, saved)],
            remaining,
            merged["metrics"],
            [saved["metrics"]],
            spec.amplitude_tolerance,
            spec.fraction_tolerance,
        )
        codes[remaining] = found[remaining]
        remaining = remaining[found[remaining] == DETERMINED]
    if stage is not None:
        codes[stage.irregular] = stage.determined[stage.irregular]
        reruns.append(("stick band", stage.summary))
    if simulated is not None:
        codes[~simulated] = INFERRED
    if spec.progress:
        print(
            f"label check: {reran[0]} of {spec.n_points} cells rerun with the kick changed "
            f"by {spec.kick_perturbation:g}, {reran[1]} of them also at dt/2; "
            f"{int((codes == UNDETERMINED).sum())} undetermined",
            file=sys.stderr,
        )
    return codes, tuple(reruns), stage


@dataclass
class StageResult:
    """The stick band's stage over the grid (irregular.py): its fields (P, N_STAGE), NaN
    where it did not run, the irregular cells, their labels from the statistics, their
    ``determined`` codes and reasons (``checks.statistical_determination``)."""

    values: np.ndarray
    irregular: np.ndarray
    labels: np.ndarray
    determined: np.ndarray
    reasons: np.ndarray
    summary: SweepSummary

    def relabel(self, labels: np.ndarray) -> np.ndarray:
        """The grid's labels with those of the irregular cells whose label the statistics
        decide (``labels.statistical_labels``)."""
        out = np.array(labels, copy=True)
        decided = self.irregular & (self.reasons != REASON_CODES["label_undecided"])
        decided &= self.reasons != REASON_CODES["long_run_failed"]
        out[decided] = self.labels[decided]
        return out


def stick_band_stage(spec: SweepSpec, merged: dict, labels, simulated=None):
    """Run the stick band's stage (``irregular.py``) where ``statistics.enabled``: the
    cells whose first run neither died out nor settled are examined, and every cell of
    the checked band runs the replicas. Returns a ``StageResult``, or None."""
    options = spec.statistics
    if spec.check == "off" or not options.enabled:
        return None
    omega0, _ = spec.flat_points()
    metrics = merged["metrics"]
    moving = ~np.isin(labels, (STATIONARY, FAILED)) & ~settled_by_first_run(metrics)
    wanted = moving | ((omega0 < CHECKED_BAND) & (options.replicas > 0))
    if simulated is not None:
        moving, wanted = moving & simulated, wanted & simulated
    digest = hashlib.sha256(np.packbits(moving).tobytes() + labels.tobytes()).hexdigest()
    stage_spec = dataclasses.replace(spec, run_root=spec.run_root / "stick-band", stage=digest)
    task = functools.partial(
        stage_tile, options=options, first_labels=np.asarray(labels), examine=moving
    )
    saved, summary = execute(stage_spec, only=np.flatnonzero(wanted), task=task, n_values=N_STAGE)
    values = np.where(saved["done"][:, None], saved["metrics"], np.nan)
    fields = {name: values[:, k] for k, name in enumerate(STAGE_FIELDS)}
    irregular = fields["motion"] == IRREGULAR
    determined, reasons, stat_labels = statistical_determination(
        fields, options.event_threshold, options.require_convergence
    )
    reasons = np.where(irregular, reasons, REASON_CODES["window_rule"]).astype(np.int8)
    return StageResult(values, irregular, stat_labels, determined, reasons, summary)


def sweep_map(*overrides: str, progress: bool = False):
    """Run a sweep from Python, with the command line's overrides; return its map.

    ``sweep_map("model=original", "grid=quick", "output.path=/tmp/m.nc")`` is
    ``python -m drillsweep`` with those overrides (saved tiles are resumed as there).
    """
    from .config import compose_config

    stability_map, _, _ = run(compose_config(f"parallel.progress={progress}", *overrides))
    return stability_map
