"""The sweep scheduler: tiles of the ω0–ν plane on joblib workers, resumable.

A sweep is validated whole before any simulation starts (``sweep_spec``). The grid's
points are dealt into tiles round-robin (tile k holds points k, k + T, k + 2T, … of the
flattened grid), so that every tile mixes cheap stable points, which stop early, with
costly unstable ones, and both workers stay busy to the end. Each tile is one joblib
task; its results are saved atomically in the run's directory as soon as it returns,
and a rerun of the same configuration computes only the points no saved tile holds.
The run directory is named by a fingerprint of everything that determines the results
(drill string, bit-rock law, solver, grid, and the source of the numerics), so tiles of
different configurations or kernel versions never mix. ``parallel.backend = dask``
sends the same tasks through joblib's Dask backend.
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
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from joblib import Parallel, delayed, parallel_config
from omegaconf import DictConfig, OmegaConf

from . import __version__
from .checks import CHECK_MODES, UNDETERMINED, candidates, determination
from .config import drillstring_from_config, section
from .laws import BitRockLaw, make_law
from .outputs import LABEL_NAMES, N_METRICS
from .parameters import DrillString
from .plane import NU_MAX, OMEGA0_RANGE, to_dimensional
from .solver import Simulator, SolverOptions
from .storage import UNKNOWN_HOST, load_tiles, save_tile
from .validation import ParameterError, check_choice, check_integer, check_real

BACKENDS = ("loky", "dask")
# the sources of the numerics: a change in any of them gives new run directories, so
# that tiles computed by an older kernel are never resumed into a map of a newer one.
# The label rules (labels.py) are not among them: labels are decided from the stored
# metrics when a map is built, so a change of a rule relabels saved tiles
NUMERICS_SOURCES = (
    "numerics/*.py",
    "laws/*.py",
    "solver.py",
    "outputs.py",
    "parameters.py",
    "plane.py",
)
# solver options that only the labels read: not part of the fingerprint
CLASSIFICATION_OPTIONS = ("stationary_tolerance", "bounce_tolerance")


def numerics_digest() -> str:
    """SHA-256 of the numerics' source files as they are on disk now."""
    digest = hashlib.sha256()
    root = Path(__file__).parent
    for pattern in NUMERICS_SOURCES:
        for path in sorted(root.glob(pattern)):
            digest.update(str(path.relative_to(root)).encode() + path.read_bytes())
    return digest.hexdigest()


def _law_source_digest(law: BitRockLaw) -> str:
    """Digest of the module that defines ``law`` (a law from outside the package)."""
    import inspect

    try:
        return hashlib.sha256(inspect.getsource(inspect.getmodule(type(law))).encode()).hexdigest()
    except (OSError, TypeError):
        return "unknown"


# taken once, at import: the digest of the code this process runs. Read again at every
# use, an edit of the sources during a sweep would move its run directory under it
NUMERICS_DIGEST = numerics_digest()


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
    """A validated sweep: the physics, the grid, where it runs and where it goes."""

    physics: Physics
    omega0: np.ndarray
    nu: np.ndarray
    backend: str = "loky"
    n_jobs: int = 2
    tile_size: int = 32
    address: str | None = None
    progress: bool = True
    output_path: Path = Path("results/map.nc")
    run_root: Path = Path("results/runs")
    config_yaml: str = ""
    check: str = "candidates"  # which labels are checked (checks.CHECK_MODES)
    kick_perturbation: float = 1e-6

    @property
    def shape(self) -> tuple[int, int]:
        return (self.nu.size, self.omega0.size)

    @property
    def n_points(self) -> int:
        return self.nu.size * self.omega0.size

    @functools.cached_property
    def fingerprint(self) -> str:
        return self.physics.fingerprint(self.omega0, self.nu)

    @property
    def run_dir(self) -> Path:
        return self.run_root / f"{self.physics.law.model}-{self.fingerprint[:12]}"

    def flat_points(self) -> tuple[np.ndarray, np.ndarray]:
        """(ω0, ν) of every grid point in C order over dims (nu, omega0)."""
        nu, omega0 = np.meshgrid(self.nu, self.omega0, indexing="ij")
        return omega0.ravel(), nu.ravel()


# solver options that only some settings read: (option, read only where, predicate)
_SURFACE = ("solver.depth_of_cut = surface", lambda s: s.depth_of_cut == "surface")
_IMPLICIT = ("solver.integrator = linear_acceleration", lambda s: s.integrator != "rk4")
_EARLY = ("solver.early_stop = true", lambda s: s.early_stop)
_READ_ONLY_WHERE = (
    ("surface_nodes_per_step", *_SURFACE),
    ("iteration_tolerance", *_IMPLICIT),
    ("max_iterations", *_IMPLICIT),
    ("early_stop_tolerance", *_EARLY),
    ("check_interval", *_EARLY),
)


def _warn_of_ignored_settings(solver: SolverOptions) -> None:
    """Warn of a solver option set away from its default where nothing reads it."""
    default = SolverOptions()
    for name, where, read in _READ_ONLY_WHERE:
        if getattr(solver, name) != getattr(default, name) and not read(solver):
            warnings.warn(
                f"solver.{name} = {getattr(solver, name)!r} is ignored: it is read only "
                f"where {where}",
                stacklevel=3,
            )


def _grid_axis(name: str, low, high, count) -> np.ndarray:
    count = check_integer(f"grid.n_{name}", count, lower=1, upper=100_000)
    # the operating window of plane.py (ν > 0: a sweep simulates every point)
    bounds = {"lower": OMEGA0_RANGE[0], "upper": OMEGA0_RANGE[1]}
    if name == "nu":
        bounds = {"lower": 0.0, "lower_open": True, "upper": NU_MAX}
    low = check_real(f"grid.{name}_min", low, **bounds)
    high = check_real(f"grid.{name}_max", high, **bounds)
    if count > 1 and not high > low:
        raise ParameterError(f"grid.{name}_max", high, f"> grid.{name}_min = {low}")
    if count == 1 and high != low:
        raise ParameterError(f"grid.{name}_max", high, f"= grid.{name}_min when n_{name} = 1")
    return np.linspace(low, high, count)


def sweep_spec(cfg: DictConfig) -> SweepSpec:
    """Validate a composed config whole and turn it into a ``SweepSpec``."""
    drillstring = drillstring_from_config(cfg.drillstring)
    model = section(cfg, "model")
    law = make_law(model.pop("name"), **model)
    solver = SolverOptions(**section(cfg, "solver"))
    _warn_of_ignored_settings(solver)
    grid = section(cfg, "grid")
    omega0 = _grid_axis("omega0", grid["omega0_min"], grid["omega0_max"], grid["n_omega0"])
    nu = _grid_axis("nu", grid["nu_min"], grid["nu_max"], grid["n_nu"])
    # the shortest delay of the grid is at its highest rotation speed
    solver.check_point(float(omega0.max()), float(nu.min()), drillstring)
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
    solver.check_memory(n_jobs if parallel["backend"] == "loky" else 1)
    output = section(cfg, "output")
    check_output_path("output.path", output["path"], bool(output.get("overwrite", False)))
    checking = section(cfg, "check")
    check_mode = check_choice("check.labels", checking["labels"], CHECK_MODES)
    perturbation = check_real(
        "check.kick_perturbation",
        checking["kick_perturbation"],
        lower=0.0,
        upper=1e-3,
        lower_open=True,
    )
    if check_mode != "off":  # the recheck at dt/2 keeps twice the buffers: refused now
        dataclasses.replace(solver, dt=solver.dt / 2).check_memory(
            n_jobs if parallel["backend"] == "loky" else 1
        )
    return SweepSpec(
        physics=Physics(drillstring, law, solver),
        omega0=omega0,
        nu=nu,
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
    )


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
    """Simulate the points of one tile.

    Returns (indices, statuses, metrics, seconds, host). Runs in a worker process. A
    numerical failure is a point's status, never an exception; the labels are decided
    from the metrics when the map is built. ``seconds`` is the time spent inside the
    compiled kernel, for the share of time the sweep spends outside it; ``host`` is the
    worker's ``compute_host()``.
    """
    simulator = Simulator(physics.drillstring, physics.law, physics.solver)
    statuses = np.empty(indices.size, dtype=np.int8)
    metrics = np.empty((indices.size, N_METRICS))
    for k, (w, v) in enumerate(zip(omega0[indices], nu[indices], strict=True)):
        result = simulator.run(float(w), float(v))
        statuses[k], metrics[k] = result.status, result.metrics
    return indices, statuses, metrics, simulator.kernel_seconds, compute_host()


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

    def __str__(self) -> str:
        counts = ", ".join(f"{name} {count}" for name, count in self.label_counts.items())
        rate = self.computed_points / self.wall_seconds if self.wall_seconds > 0 else 0.0
        return (
            f"{self.computed_points} points computed ({rate:.1f} points/s, "
            f"{self.computed_tiles} tiles), {self.reused_points} reused from saved tiles; "
            f"labels: {counts}"
        )


DASK_CONNECT_SECONDS = 10  # how long to wait for a Dask scheduler before refusing it


def _connect(address: str):
    """A Dask client of the scheduler at ``address``, or a ParameterError naming it."""
    from dask.distributed import Client

    try:
        return Client(address, timeout=f"{DASK_CONNECT_SECONDS}s")
    except (OSError, TimeoutError, ValueError) as error:
        raise ParameterError(
            "parallel.address",
            address,
            f"the address of a running Dask scheduler (none answered within "
            f"{DASK_CONNECT_SECONDS} s: {type(error).__name__})",
        ) from None


def _backend_context(spec: SweepSpec):
    if spec.backend == "dask":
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
        return client, parallel_config(backend="dask")
    return None, parallel_config(backend="loky", n_jobs=spec.n_jobs)


class SweepError(RuntimeError):
    """A sweep could not go on (no space left, workers dying again and again, ...)."""


MAX_ATTEMPTS = 3  # rounds of tiles after workers died, before giving up


def _check_writable(field: str, directory: Path) -> None:
    """Raise a ParameterError now if files cannot be created in ``directory``."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=directory, prefix=".drillsweep-probe-"):
            pass
    except OSError as error:
        raise ParameterError(field, str(directory), f"a writable directory ({error})") from None


def _flatten(tree, prefix="") -> dict:
    if isinstance(tree, dict):
        out = {}
        for key, value in tree.items():
            out.update(_flatten(value, f"{prefix}{key}."))
        return out
    return {prefix[:-1]: tree}


def _previous_configurations(spec: SweepSpec) -> list[str]:
    """Messages on earlier run directories of this output that used other settings."""
    import yaml

    ignored = ("parallel.", "output.", "hydra.", "check.")
    mine = {
        k: v
        for k, v in _flatten(yaml.safe_load(spec.config_yaml) or {}).items()
        if not k.startswith(ignored)
    }
    messages = []
    for other in sorted(spec.run_root.glob(f"{spec.physics.law.model}-*/config.yaml")):
        if other.parent == spec.run_dir:
            continue
        theirs = _flatten(yaml.safe_load(other.read_text()) or {})
        if theirs.get("output.path") != str(spec.output_path):
            continue
        theirs = {k: v for k, v in theirs.items() if not k.startswith(ignored)}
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
) -> tuple[dict, SweepSummary]:
    """Compute every point of the grid that no saved tile holds; return all results.

    ``only`` (flat indices) restricts the work to those points (the others stay not
    done). ``on_tile(n_done)`` is called in the parent after each tile is saved, and
    ``task`` replaces ``run_tile`` (both for tests that inject faults). A worker that dies
    mid-tile loses only that tile: the unfinished points are dealt into new tiles and
    run again, up to ``MAX_ATTEMPTS`` rounds.
    """
    from joblib.externals.loky.process_executor import TerminatedWorkerError

    start = time.perf_counter()
    _check_writable("output.run_dir", spec.run_dir)
    _check_writable("output.path", spec.output_path.parent)
    if spec.backend == "dask" and spec.address:
        _connect(spec.address).close()  # refused now, before any work, if nothing answers
    for message in _previous_configurations(spec):
        warnings.warn(message, stacklevel=2)
    (spec.run_dir / "config.yaml").write_text(spec.config_yaml)
    saved = load_tiles(spec.run_dir, spec.fingerprint, spec.n_points, N_METRICS)
    wanted = np.ones(spec.n_points, bool)
    if only is not None:
        wanted[:] = False
        wanted[only] = True
    initially_done = int((saved["done"] & wanted).sum())
    omega0, nu = spec.flat_points()
    computed_tiles = 0
    kernel_seconds = 0.0
    if not saved["done"][wanted].all():
        prepare_kernel(spec.physics, announce=_announce if spec.progress else None)
    from tqdm import tqdm

    bar = tqdm(
        total=int(wanted.sum()),
        initial=initially_done,
        unit="pt",
        desc=f"{spec.physics.law.model} sweep",
        disable=not spec.progress,
        smoothing=0.1,
    )
    try:
        with terminate_as_interrupt():
            for attempt in range(1, MAX_ATTEMPTS + 1):
                todo = np.flatnonzero(~saved["done"] & wanted)
                tiles = plan_tiles(todo, spec.tile_size, spec.n_jobs)
                if not tiles:
                    break
                client, context = _backend_context(spec)
                try:
                    with context:
                        jobs = Parallel(n_jobs=spec.n_jobs, return_as="generator_unordered")
                        for result in jobs(
                            delayed(task)(spec.physics, omega0, nu, tile) for tile in tiles
                        ):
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
                            computed_tiles += 1
                            kernel_seconds += seconds
                            bar.update(indices.size)
                            if on_tile is not None:
                                on_tile(computed_tiles)
                except (TerminatedWorkerError, BrokenProcessPool) as error:
                    if attempt == MAX_ATTEMPTS:
                        raise SweepError(
                            f"workers died {MAX_ATTEMPTS} times ({error}); "
                            f"{int(saved['done'].sum())} of {spec.n_points} points are saved "
                            f"in {spec.run_dir}; run the same command again to resume"
                        ) from error
                    warnings.warn(
                        f"a worker died ({type(error).__name__}); the unfinished tiles run again",
                        stacklevel=2,
                    )
                finally:
                    if client is not None:
                        client.close()
    finally:
        bar.close()
    _warn_of_mixed_hosts(spec, saved)
    from .maps import label_points

    labels = label_points(spec, saved)
    counts = np.bincount(labels.astype(np.int64), minlength=len(LABEL_NAMES))
    summary = SweepSummary(
        computed_points=int(wanted.sum() - initially_done),
        reused_points=initially_done,
        computed_tiles=computed_tiles,
        wall_seconds=time.perf_counter() - start,
        kernel_seconds=kernel_seconds,
        label_counts={name: int(c) for name, c in zip(LABEL_NAMES, counts, strict=True)},
    )
    return saved, summary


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
    merged, summary = execute(spec, on_tile=on_tile)
    stability_map = build_map(spec, merged, check_labels(spec, merged))
    try:
        write_dataset(stability_map, spec.output_path)
    except OSError as error:
        raise SweepError(
            f"cannot write the map {spec.output_path}: {error}. All points are saved in "
            f"{spec.run_dir}; fix the cause and run the same command again (nothing is "
            "recomputed)"
        ) from error
    return stability_map, summary, spec


def check_specs(spec: SweepSpec) -> tuple[SweepSpec, SweepSpec]:
    """The sweeps that recheck labels: the step halved, and the kick perturbed.

    Each keeps its tiles in a folder of its own under the run directory's root, so that
    it resumes as any sweep and is never mixed with the first runs.
    """
    solver = spec.physics.solver
    half = dataclasses.replace(solver, dt=solver.dt / 2)
    kicked = dataclasses.replace(solver, kick=solver.kick * (1.0 + spec.kick_perturbation))
    return tuple(
        dataclasses.replace(
            spec,
            physics=dataclasses.replace(spec.physics, solver=options),
            run_root=spec.run_root / folder,
        )
        for options, folder in ((half, "check-half-step"), (kicked, "check-kick"))
    )


def check_labels(spec: SweepSpec, merged: dict) -> np.ndarray | None:
    """The ``determined`` codes of the grid (``checks.py``), or None when not checked."""
    if spec.check == "off":
        return None
    from .maps import label_points

    labels = label_points(spec, merged)
    if spec.check == "all":
        checked = np.arange(spec.n_points)
    else:
        rotation_speed, _ = to_dimensional(*spec.flat_points(), spec.physics.drillstring)
        checked = candidates(
            labels,
            merged["metrics"],
            spec.shape,
            rotation_speed,
            spec.physics.solver.stationary_tolerance,
        )
    rechecks = []
    for recheck in check_specs(spec):
        saved, _ = execute(recheck, only=checked)
        rechecks.append(label_points(recheck, saved))
    codes = determination(labels, rechecks, checked)
    if spec.progress:
        print(
            f"label check: {checked.size} of {spec.n_points} cells rerun at dt/2 and with "
            f"the kick changed by {spec.kick_perturbation:g}; "
            f"{int((codes == UNDETERMINED).sum())} undetermined",
            file=sys.stderr,
        )
    return codes


def sweep_map(*overrides: str, progress: bool = False):
    """Run a sweep from Python, with the command line's overrides; return its map.

    ``sweep_map("model=original", "grid=quick", "output.path=/tmp/m.nc")`` is
    ``python -m drillsweep`` with those overrides (saved tiles are resumed as there).
    """
    from .config import compose_config

    stability_map, _, _ = run(compose_config(f"parallel.progress={progress}", *overrides))
    return stability_map
