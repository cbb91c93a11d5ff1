"""The plan of a sweep: its points dealt into tiles.

The points of each slice are dealt into tiles round-robin (tile k holds points k, k + T,
k + 2T, … of the flattened slice), so that every tile mixes cheap stable points, which
stop early, with costly unstable ones, and both workers stay busy to the end.
"""

import math

import numpy as np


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
