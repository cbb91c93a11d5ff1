"""Configuration to ``SweepSpec``: every setting validated, the whole sweep checked (its
points, its buffers, its output), before any simulation starts."""

import dataclasses
import os
import warnings
from pathlib import Path

import numpy as np
from omegaconf import DictConfig, OmegaConf

from ..axes import parameter_axes, plane_axes
from ..checks import CHECK_MODES
from ..config import check_settings, drillstring_from_config, section
from ..irregular import StatisticsOptions
from ..laws import make_law
from ..solver import SolverOptions
from ..solver import _physical_memory as physical_memory  # the workers' budget's too
from ..validation import ParameterError, check_choice, check_integer, check_real
from .physics import Physics
from .plan import check_memory
from .spec import SweepSpec

BACKENDS = ("loky", "dask")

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


def _checked_points(spec: SweepSpec, index: int) -> tuple[np.ndarray, np.ndarray]:
    """The points of slice ``index`` whose checks (``SolverOptions.check_point``) stand for
    all of its plane: in the ω0–ν plane, whose checks look at each coordinate on its own,
    every value of each axis paired with the first of the other (the first failing point
    in C order is among them), else every point of the plane."""
    if not spec.in_omega0_nu:
        return spec.slice_points(index)
    rows, columns = spec.plane
    cells = np.concatenate([np.arange(columns.size), np.arange(rows.size) * columns.size])
    return spec.slice_points(index, cells)


def _check_slices(spec: SweepSpec, workers: int) -> None:
    """Every slice's physics and points valid, its buffers within memory, before any work."""
    solvers = {}
    for index, physics in enumerate(spec.slices):
        omega0, nu = _checked_points(spec, index)
        physics.solver.check_point(omega0, nu, physics.drillstring)
        solvers[physics.solver] = None
    check_memory(spec, physical_memory())  # the grid's results and map, here
    for solver in solvers:  # each worker's buffers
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
