"""Adaptive refinement of a map (``grid.refine = K``): simulate where the labels change.

Most of a stability map lies far from any boundary, where every cell has the label of
its neighbours. With ``grid.refine = K`` the sweep simulates the configured grid's
points on a lattice of every 2^K-th row and column first (the last row and column
always included), and then, level by level, halves the lattice's spacing only inside
the rectangles whose four corners do not share a label, and inside every rectangle
next to one of those (its eight neighbours), so that a boundary that crosses a
rectangle's side is followed into the next level even where it leaves the corners
unchanged. The new lattice points inside the other rectangles take their corners'
common label without being simulated: they are *inferred*. A corner that was inferred
at an earlier level and falls inside a rectangle being refined is simulated, and where
its label turns out another, the level is planned again with it, until no rectangle of
the level changes. At the end every cell of the full grid is labelled; the map's
``inferred`` variable says which were simulated (0) and which inferred (1), the
metrics of an inferred cell are NaN, its status −1 and its ``determined`` flag
``inferred``. Points that saved tiles hold (a full sweep of the same grid, or one with
another K) count as simulated, with their own labels.

The plane is the last two dims of the sweep: every slice of an N-dimensional sweep (a
value of each parameter axis) is refined on its own plane, all slices at once. The
points are computed by ``sweep.execute`` with ``only``: tiled, saved, resumed and run in
parallel as any sweep, so that an interrupted refined sweep resumes where it stopped
(its decisions depend only on the saved labels, so they repeat).

What it can miss: an island of another label that lies wholly inside one coarse
rectangle and its neighbours, touching none of their corners; ``docs/sweep.md`` gives
how many cells the refined Fig. 5 maps differ in from the full ones.
"""

import numpy as np


def lattice(n: int, stride: int) -> np.ndarray:
    """Indices 0, stride, 2 stride, ... of an axis of ``n`` points, and always n − 1."""
    return np.union1d(np.arange(0, n, max(stride, 1)), [n - 1])


def _containing(points: np.ndarray, lines: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each of ``points`` (indices on a finer lattice), the two intervals of the
    coarse ``lines`` that hold it (the same one twice unless it lies on a line)."""
    last = max(lines.size - 2, 0)
    upper = np.clip(np.searchsorted(lines, points, side="right") - 1, 0, last)
    lower = np.where((points == lines[upper]) & (upper > 0), upper - 1, upper)
    return lower, upper


def _dilate(active: np.ndarray) -> np.ndarray:
    """``active`` (S, R, C) with each rectangle's eight neighbours set too."""
    out = active.copy()
    for axis in (1, 2):
        grown = out.copy()
        index = [slice(None)] * 3
        index[axis] = slice(1, None)
        other = list(index)
        other[axis] = slice(None, -1)
        grown[tuple(index)] |= out[tuple(other)]
        grown[tuple(other)] |= out[tuple(index)]
        out = grown
    return out


def refine(n_slices: int, plane_shape: tuple[int, int], levels: int, compute) -> tuple:
    """Label every cell of ``n_slices`` planes of ``plane_shape``, simulating few.

    ``compute(flat)`` simulates the points of the flat indices ``flat`` (into the
    sweep's C-order points: slice, row, column) and returns their label codes.
    Returns the labels (S, rows, columns) and the mask of the simulated cells.
    """
    labels, simulated = _refine(n_slices, plane_shape, levels, compute, classes=None)
    return labels.astype(np.int8), simulated


def refine_values(n_slices: int, plane_shape: tuple[int, int], levels: int, compute, classes):
    """A smooth field over the planes, computed where ``classes`` of it changes.

    As ``refine``, with ``compute(flat)`` returning values (float) and ``classes(values)``
    the codes whose disagreement at a rectangle's corners refines it (the sign of a
    growth rate, say). A point not computed takes the bilinear interpolation of the
    corners of its rectangle, which share one class; for a class that is a sign, the
    interpolation (a convex combination) keeps it. Returns the values and the mask of
    the computed points.
    """
    return _refine(n_slices, plane_shape, levels, compute, classes=classes)


def _bilinear(values, r, c, r_new, c_new, row_hi, col_hi):
    """``values`` on the lattice r × c interpolated to r_new × c_new, per slice; each new
    point in the rectangle that ``row_hi`` and ``col_hi`` name (intervals of r and c)."""
    known = values[:, r][:, :, c]

    def weights(lines, points, interval):
        low = interval
        high = np.minimum(interval + 1, lines.size - 1)
        span = (lines[high] - lines[low]).astype(float)
        t = np.where(span > 0, (points - lines[low]) / np.where(span > 0, span, 1.0), 0.0)
        return low, high, t

    r_lo, r_hi, tr = weights(r, r_new, row_hi)
    c_lo, c_hi, tc = weights(c, c_new, col_hi)
    tr, tc = tr[None, :, None], tc[None, None, :]
    top = known[:, r_lo][:, :, c_lo] * (1 - tc) + known[:, r_lo][:, :, c_hi] * tc
    bottom = known[:, r_hi][:, :, c_lo] * (1 - tc) + known[:, r_hi][:, :, c_hi] * tc
    return top * (1 - tr) + bottom * tr


def _refine(n_slices, plane_shape, levels, compute, classes):
    """The refinement of ``refine`` and ``refine_values`` (``classes`` None: the values
    are labels, compared as they are and filled from a rectangle's first corner)."""
    rows, cols = plane_shape
    values = np.full((n_slices, rows, cols), np.nan)
    simulated = np.zeros((n_slices, rows, cols), bool)
    codes = (lambda x: x) if classes is None else classes

    def simulate(mask_s, mask_r, mask_c):
        flat = np.ravel_multi_index((mask_s, mask_r, mask_c), values.shape)
        flat = flat[~simulated.ravel()[flat]]
        if flat.size:
            values.ravel()[flat] = compute(flat)
            simulated.ravel()[flat] = True

    stride = 2 ** max(levels, 0)
    r, c = lattice(rows, stride), lattice(cols, stride)
    s_grid, r_grid, c_grid = np.meshgrid(np.arange(n_slices), r, c, indexing="ij")
    simulate(s_grid.ravel(), r_grid.ravel(), c_grid.ravel())
    while stride > 1:
        stride //= 2
        r_new, c_new = lattice(rows, stride), lattice(cols, stride)
        row_lo, row_hi = _containing(r_new, r)
        col_lo, col_hi = _containing(c_new, c)
        while True:
            corners = codes(values[:, r][:, :, c])
            for axis in (1, 2):  # one row or one column: a line of rectangles of no height
                if corners.shape[axis] < 2:
                    corners = np.concatenate([corners] * 2, axis=axis)
            top = corners[:, :-1, :-1]
            differ = (
                (top != corners[:, 1:, :-1])
                | (top != corners[:, :-1, 1:])
                | (top != corners[:, 1:, 1:])
            )
            active = _dilate(differ)
            lo_r, hi_r = (np.minimum(x, active.shape[1] - 1) for x in (row_lo, row_hi))
            lo_c, hi_c = (np.minimum(x, active.shape[2] - 1) for x in (col_lo, col_hi))
            inside = np.zeros((n_slices, r_new.size, c_new.size), bool)
            for i in (lo_r, hi_r):
                for j in (lo_c, hi_c):
                    inside |= active[:, i][:, :, j]
            todo = inside & ~simulated[:, r_new][:, :, c_new]
            if not todo.any():
                break
            s_idx, i_idx, j_idx = np.nonzero(todo)
            simulate(s_idx, r_new[i_idx], c_new[j_idx])
        # the points of the new lattice left unsimulated lie in rectangles whose corners
        # agree: they take that label, or the values' interpolation
        if classes is None:
            fill = values[:, r[row_hi]][:, :, c[col_hi]]  # each rectangle's first corner
        else:
            fill = _bilinear(values, r, c, r_new, c_new, row_hi, col_hi)
        sub = values[:, r_new][:, :, c_new]
        known = simulated[:, r_new][:, :, c_new]
        values[np.ix_(np.arange(n_slices), r_new, c_new)] = np.where(known, sub, fill)
        r, c = r_new, c_new
    return values, simulated
