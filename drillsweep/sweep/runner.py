"""The run of a sweep's tiles: on the workers, each saved as it returns, resumed from
the saved tiles of the same configuration.

Each tile is saved atomically in the run's directory as soon as it returns, and a rerun
of the same configuration computes only the points no saved tile holds. The run
directory is named by a fingerprint of everything that determines the results (drill
string, bit-rock law, solver, grid and axes, and the source of the numerics), so tiles
of different configurations or kernel versions never mix.
"""

import contextlib
import sys
import time
import warnings
from collections.abc import Callable

import numpy as np

from .._version import __version__
from ..numerics.layout import M_STEPS
from ..outputs import N_METRICS
from ..storage import UNKNOWN_HOST, SweepResults, TileResult, load_tiles, save_tile
from .executors import WorkersDied, dask_client, run_unordered, terminate_as_interrupt
from .labelling import label_points
from .plan import plan_slice_tiles
from .rundir import prepare_run_dir
from .spec import SweepSpec
from .summary import SweepSummary, label_counts
from .tasks import prepare_kernel, run_tile


class SweepError(RuntimeError):
    """A sweep could not go on (no space left, workers dying again and again, ...)."""


MAX_ATTEMPTS = 3  # runs of one tile whose workers die, before giving up


def announce(message: str) -> None:
    print(f"drillsweep: {message} ...", file=sys.stderr, flush=True)


def execute(
    spec: SweepSpec,
    *,
    on_tile: Callable[[int], None] | None = None,
    task: Callable | None = None,
    only: np.ndarray | None = None,
    saved: SweepResults | None = None,
    n_values: int = N_METRICS,
) -> tuple[SweepResults, SweepSummary]:
    """Compute every point of the grid that no saved tile holds; return all results.

    ``only`` (flat indices) restricts the work to those points (the others stay not
    done). ``saved``: the merged tiles of an earlier call on the same spec, updated in
    place, instead of reading every tile again (adaptive refinement calls this once per
    round). ``on_tile(n_done)`` is called in the parent after each tile is saved, and
    ``task`` replaces ``run_tile`` (both for tests that inject faults). Each tile is saved
    as it finishes; a worker that dies mid-tile loses only that tile, which runs again,
    up to ``MAX_ATTEMPTS`` times (``sweep/executors.py``). ``n_values``: the values a task
    returns per point, the kernel's metrics but for the stick band's stage (irregular.py).
    """

    start = time.perf_counter()
    task = task or run_tile  # looked up now: a test may stand in for the kernel
    prepare_run_dir(spec)
    if saved is None:
        saved = load_tiles(spec.run_dir, spec.fingerprint, spec.n_points, n_values)
    wanted = np.ones(spec.n_points, bool)
    if only is not None:
        wanted[:] = False
        wanted[only] = True
    initially_done = int((saved.done & wanted).sum())
    if not saved.done[wanted].all():
        for physics in dict.fromkeys(spec.slices):  # each kernel the slices need, once
            prepare_kernel(physics, announce=announce if spec.progress else None)
    todo = np.flatnonzero(~saved.done & wanted)
    computed_tiles, kernel_seconds = _run_tiles(
        spec, todo, saved, task, on_tile, total=int(wanted.sum()), initial=initially_done
    )
    _warn_of_mixed_hosts(spec, saved)
    computed = todo[saved.done[todo]]
    runs = n_values == N_METRICS  # a sweep's runs, not the stage's values
    summary = SweepSummary(
        computed_points=int(wanted.sum() - initially_done),
        reused_points=initially_done,
        computed_tiles=computed_tiles,
        wall_seconds=time.perf_counter() - start,
        kernel_seconds=kernel_seconds,
        label_counts=label_counts(label_points(spec, saved)) if runs else {},
        # the stage's values count no steps: its runs are of several kinds and lengths
        computed_steps=int(np.nansum(saved.metrics[computed, M_STEPS])) if runs else None,
        workers=spec.n_jobs if spec.backend == "loky" else None,
    )
    return saved, summary


def _phase(spec: SweepSpec) -> str:
    """What a run of tiles is, for its progress bar: the sweep's first runs, a rerun of
    the label check (tiles under run_dir/check-*), or the stick band's stage."""
    if spec.stage:
        return "stick band"
    if spec.run_root.name.startswith("check-"):
        return f"label check, {spec.run_root.name.removeprefix('check-').replace('-', ' ')}"
    return "sweep"


def _run_tiles(spec: SweepSpec, todo, saved: SweepResults, task, on_tile, *, total, initial):
    """Run the points ``todo`` in tiles, saving each tile and merging it into ``saved``
    as it returns; (tiles computed, seconds in the kernel summed over the workers).

    ``total`` and ``initial`` are the progress bar's points wanted and done before.
    """
    from tqdm import tqdm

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
        (task, (spec.slices[tile[0] // spec.plane_size], *spec.points(tile), tile))
        for tile in tiles
    ]
    computed_tiles = 0
    kernel_seconds = 0.0
    try:
        with (
            terminate_as_interrupt(),
            dask_client(spec.backend, spec.address, spec.n_jobs) as client,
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
            f"{error}; {int(saved.done.sum())} of {spec.n_points} points are saved "
            f"in {spec.run_dir}; run the same command again to resume"
        ) from error
    finally:
        bar.close()
    return computed_tiles, kernel_seconds


def _merge_tile(spec: SweepSpec, saved: SweepResults, result) -> tuple[int, float]:
    """Save a tile a worker returned and merge it into ``saved``; (points, kernel seconds)."""
    if not isinstance(result, TileResult):
        raise SweepError(
            "a worker returned a tile in another format: it runs "
            "another version of drillsweep than this process "
            f"({__version__}); give every worker the same one"
        )
    _save(spec, result)
    saved.merge(result)
    return result.indices.size, result.seconds


def _warn_of_mixed_hosts(spec: SweepSpec, saved: SweepResults) -> None:
    hosts = saved.hosts[saved.done]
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


def _save(spec: SweepSpec, tile: TileResult) -> None:
    try:
        save_tile(
            spec.run_dir, spec.fingerprint, tile.indices, tile.statuses, tile.metrics, tile.host
        )
    except OSError as error:
        raise SweepError(
            f"cannot save a finished tile in {spec.run_dir}: {error}. Every tile saved "
            "before is intact; free the space (or fix the directory) and run the same "
            "command again to resume"
        ) from error
