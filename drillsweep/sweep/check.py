"""The label check as a stage of the sweep: which cells are rerun (``checks.candidates``),
the reruns with the kick changed and at dt/2, the stick band's stage for the irregular
cells, and the ``determined`` code of every cell (``checks.py``)."""

import dataclasses
import sys

import numpy as np

from ..checks import (
    DETERMINED,
    INFERRED,
    PRESUMED,
    UNDETERMINED,
    candidates,
    determination,
)
from ..plane import to_dimensional
from ..storage import SweepResults
from .labelling import label_points
from .runner import execute
from .spec import SweepSpec
from .stick_band import StageResult, stick_band_stage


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


def _checked_cells(spec: SweepSpec, merged: SweepResults, labels) -> np.ndarray:
    """The flat indices of the cells ``check.labels`` reruns: every one, or the
    candidates of ``checks.candidates``, which looks at each slice's plane on its own."""
    if spec.check == "all":
        return np.arange(spec.n_points)
    picked = []
    for index, physics in enumerate(spec.slices):
        part = spec.slice_part(index)
        omega0, nu = spec.slice_points(index)
        rotation_speed, _ = to_dimensional(omega0, nu, physics.drillstring)
        rule = candidates(
            labels[part],
            merged.metrics[part],
            spec.plane_shape,
            rotation_speed,
            physics.solver.stationary_tolerance,
            physics.solver.decay_ceiling,
            omega0,
        )
        picked.append(rule + part.start)
    return np.concatenate(picked)


def check_labels(
    spec: SweepSpec, merged: SweepResults, labels=None, simulated=None
) -> tuple[np.ndarray | None, tuple, StageResult | None]:
    """The ``determined`` codes of the grid (``checks.py``), or None when not checked, and
    the (name, SweepSummary) of each rerun, and the stick band's ``StageResult`` (None
    where the stage does not run).

    ``labels`` (P,): every cell's label where some were inferred (``execute_refined``),
    whose ``simulated`` mask (P,) limits the check to the simulated cells; an inferred
    cell gets the code ``INFERRED``.
    """
    if spec.check == "off":
        return None, (), None
    if labels is None:
        labels = label_points(spec, merged)
    checked = _checked_cells(spec, merged, labels)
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
            merged.metrics,
            [saved.metrics],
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
