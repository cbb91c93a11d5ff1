"""What a sweep did, for its summary line: points computed and reused, time, labels."""

from dataclasses import dataclass

import numpy as np

from ..outputs import LABEL_NAMES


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


def label_counts(labels: np.ndarray) -> dict:
    """How many points carry each label, by name."""
    counts = np.bincount(labels.astype(np.int64), minlength=len(LABEL_NAMES))
    return {name: int(c) for name, c in zip(LABEL_NAMES, counts, strict=True)}
