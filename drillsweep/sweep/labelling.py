"""The labels of a sweep's results, each slice's with its own solver's tolerances."""

import numpy as np

from ..labels import classify_many
from ..storage import SweepResults
from .spec import SweepSpec


def label_points(spec: SweepSpec, results: SweepResults) -> np.ndarray:
    """Label codes of the flattened grid from the stored statuses and metrics."""
    return label_metrics(spec, results.statuses, results.metrics)


def label_metrics(spec: SweepSpec, statuses: np.ndarray, metrics: np.ndarray) -> np.ndarray:
    """Label codes of the flattened grid from kernel ``statuses`` (P,) and ``metrics``
    (P, N_METRICS)."""
    labels = np.empty(spec.n_points, dtype=np.int8)
    for index, physics in enumerate(spec.slices):
        part = spec.slice_part(index)
        solver = physics.solver
        labels[part] = classify_many(
            statuses[part],
            metrics[part],
            solver.stationary_tolerance,
            solver.bounce_tolerance,
            solver.decay_rate,
            solver.decay_ceiling,
        )
    return labels
