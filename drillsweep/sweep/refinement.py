"""Adaptive refinement as a stage of the sweep: the runs ``refine.refine`` asks for,
round by round, and the labels of every cell, simulated or inferred."""

import time
from collections.abc import Callable

import numpy as np

from ..refine import refine
from ..storage import SweepResults
from .labelling import label_points
from .runner import execute
from .spec import SweepSpec
from .summary import SweepSummary, label_counts


def execute_refined(
    spec: SweepSpec, *, on_tile: Callable[[int], None] | None = None
) -> tuple[SweepResults, SweepSummary, np.ndarray, np.ndarray]:
    """``execute`` for ``grid.refine = K``: simulate the cells ``refine.refine`` asks for.

    Returns the merged ``SweepResults``, a summary over all rounds, the labels of every cell
    (P,) (simulated or inferred) and the mask (P,) of the simulated ones.
    """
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
    held = merged.done & ~simulated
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
