"""The plan of a sweep: its points dealt into tiles.

The points of each slice are dealt into tiles round-robin (tile k holds points k, k + T,
k + 2T, … of the flattened slice), so that every tile mixes cheap stable points, which
stop early, with costly unstable ones, and both workers stay busy to the end.

Before any work, ``check_memory`` counts what the sweep's own process will hold over
the whole grid (its results, the plan, the labels and the map) and refuses a grid that
would not fit.
"""

import math

import numpy as np

from ..batch_means import QUANTITIES, SHARES
from ..irregular import N_STAGE
from ..outputs import HALF_RANGES, METRICS, N_METRICS, RENAMED
from ..validation import ParameterError
from .spec import SweepSpec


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


# ---- the memory the sweep's process holds, counted before any work ---------------------

# the parent process's share of this machine's memory: the workers' buffers have the
# other half (``SolverOptions.check_memory``)
MEMORY_SHARE = 0.5
RESULT_BYTES = 8 * N_METRICS + 1 + 1 + 8  # metrics, status, done, host (a reference)
PLAN_BYTES = 1 + 3 * 8 + 2 * 8  # wanted, the points to do and their tiles, tiles' (ω0, ν)
LABEL_BYTES = 4 * 1  # the labels and their copies (int8)
# the map's variables: the half ranges, the metrics it keeps, the renamed ones and the
# linear growth rate (float64), label, status, determined, inferred (int8), and a copy
# of the largest while it is built and written
MAP_BYTES = 8 * (len(HALF_RANGES) + sum(m.map_variable for m in METRICS) + len(RENAMED) + 1)
MAP_BYTES += 4 + 8
STAGE_MAP_VARIABLES = 4 * len(QUANTITIES) + 4 + len(SHARES) + 3  # stick_band.stage_variables
# the driller's plane: its points (ω0, ν), from the law's inverse of eq. 10 point by point,
# and the linear theory's rate at every point, through Python objects (5.4 kB a point,
# measured): such planes are small
DRILLER_PLANE_BYTES = 5600
REFINE_BYTES = 8 * 25  # refinement's masks, lattices and interpolated growth rates
CHECK_BYTES = 8 * 20  # the codes and the comparisons of a rerun with the first run
# temporaries as the map is built and written: the half ranges' differences, the plane's
# coordinates, the linear theory's grid
ASSEMBLY_BYTES = 8 * 12
# what the process holds beyond the grid's arrays (the linear theory's matrices, the
# kernel's dispatcher, the map's writer): 13 MB measured, counted with a margin
FIXED_BYTES = 64 * 2**20


def bytes_per_point(spec: SweepSpec) -> int:
    """The bytes the sweep's own process holds per point of its grid, at its peak.

    Counted from what it keeps over the whole grid: the results (``storage.SweepResults``),
    the plan's indices and points, the labels, and the map; with the label check, the
    results of a rerun beside the first ones (and the one before, until it is let go);
    with the stick band's stage, its fields (three copies as it decides) and its map
    variables; with refinement, its arrays. Beyond these the process holds
    ``FIXED_BYTES``. ``tests/test_memory.py`` holds the count against the peak that
    tracemalloc measures of sweeps of two sizes, per point and in all.
    """
    need = RESULT_BYTES + PLAN_BYTES + LABEL_BYTES + MAP_BYTES + ASSEMBLY_BYTES
    if not spec.in_omega0_nu:
        need += DRILLER_PLANE_BYTES
    if spec.refine:
        need += REFINE_BYTES
    if spec.check != "off":
        need += 2 * RESULT_BYTES + CHECK_BYTES  # two reruns' results, their comparison
        if spec.statistics.enabled:
            need += 3 * 8 * N_STAGE + 8 * STAGE_MAP_VARIABLES
    return need


def _gib(size: float) -> str:
    for unit, scale in (("TiB", 2**40), ("GiB", 2**30), ("MiB", 2**20)):
        if size >= scale:
            return f"{size / scale:.3g} {unit}"
    return f"{size / 2**10:.3g} KiB"


def check_memory(spec: SweepSpec, memory: float) -> None:
    """Raise before any work unless the sweep's own arrays fit in ``MEMORY_SHARE`` of
    ``memory`` bytes; the error says what it needs and how many points would fit."""
    per_point = bytes_per_point(spec)
    need, budget = FIXED_BYTES + spec.n_points * per_point, MEMORY_SHARE * memory
    if need <= budget:
        return
    fits = int(max(budget - FIXED_BYTES, 0) // per_point)
    slices = spec.n_points // spec.plane_size
    side = math.isqrt(max(fits // slices, 1))
    rows, columns = (axis.name for axis in spec.plane)
    field = f"grid.n_{rows} x grid.n_{columns}" + (" x axes" if spec.axes else "")
    shape = " x ".join(str(size) for size in spec.shape)
    raise ParameterError(
        field,
        shape,
        f"a grid whose results and map fit in half of this machine's {_gib(memory)} of "
        f"memory: this one has {spec.n_points:.3g} points and needs {_gib(need)} "
        f"({per_point} bytes a point with check.labels = {spec.check}); at most {fits:.3g} "
        f"points fit, e.g. grid.n_{rows} = grid.n_{columns} = {side}"
        + (f" for each of the {slices} slices of the axes" if spec.axes else ""),
        "points",
    )
