"""How far a map's answers move when the step is halved: maps at dt, dt/2, ..., compared.

For each model the same grid is swept at the configured step and at successive halvings
of it (each an ordinary sweep, resumed from its tiles). Cells fall into three bands of
the plane: the stick band (ω0 < 2), the cells that the linear theory calls unstable, and
those it calls stable. Per band the report gives

* the share of cells whose label changes from one step to the next, over all cells and
  over the cells whose label the first map calls determined (its ``determined`` flag,
  when it has one: the same label at dt/2 and with the kick perturbed);
* among the cells that are not stationary at both the configured step and the finest,
  the share whose amplitudes (rotation speed, depth of cut) agree within ``rel`` of the
  finest step's, relatively, and whose time fractions (stick, rest, bounce) agree within
  ``fraction_tol``, absolutely (fractions of the window);
* given a map at the configured step with the kick perturbed (as the label check
  perturbs it), which of those cells' metrics the model determines: those that the
  perturbation moves by no more than the same tolerances. Where it moves them further
  (a chaotic motion, or one that changes its mind late in the run) the window's
  amplitudes are not a property of the cell, and no step can be expected to reproduce
  them; the share within tolerance is then also given over the determined cells alone.

``python -m drillsweep convergence`` runs it (``cli/convergence.py``).
"""

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import xarray as xr

from .checks import (
    AMPLITUDE_TOLERANCE,
    AMPLITUDES,
    FRACTION_TOLERANCE,
    FRACTIONS,
    STICK_BAND,
    UNDETERMINED,
    same_motion,
)
from .outputs import LABEL_CODES


def bands(stability_map: xr.Dataset) -> dict[str, np.ndarray]:
    """Boolean masks (nu, omega0) of the three bands of a map."""
    omega0 = stability_map.omega0.broadcast_like(stability_map.label).values
    growth = stability_map.linear_growth_rate.transpose(*stability_map.label.dims).values
    stick = omega0 < STICK_BAND
    return {
        "omega0 < 2": stick,
        "linearly unstable": ~stick & (growth > 0),
        "linearly stable": ~stick & ~(growth > 0),
    }


def agreement(coarse: xr.Dataset, fine: xr.Dataset, rel: float, fraction_tol: float):
    """Per cell: whether amplitudes and fractions of ``coarse`` agree with ``fine``
    (``checks.same_motion``, the rule by which the label check calls a motion kept)."""
    names = (*AMPLITUDES, *FRACTIONS)
    return same_motion(
        {n: coarse[n].values for n in names}, {n: fine[n].values for n in names}, rel, fraction_tol
    )


@dataclass
class ConvergenceReport:
    """The comparison of one model's maps at successive halvings of the step."""

    model: str
    steps: list[float]  # [s], coarsest first
    rel: float
    fraction_tol: float
    bands: dict = field(default_factory=dict)
    overall: dict = field(default_factory=dict)  # the same over the whole map
    chip_resolved: list | None = None  # ``chip_resolved_errors``, for the improved law

    def as_dict(self) -> dict:
        out = {
            "model": self.model,
            "steps_s": self.steps,
            "amplitude_tolerance_relative": self.rel,
            "fraction_tolerance_absolute": self.fraction_tol,
            "bands": self.bands,
            "overall": self.overall,
        }
        if self.chip_resolved is not None:
            out["chip_resolved"] = self.chip_resolved
        return out

    def __str__(self) -> str:
        lines = [
            f"{self.model}: steps {', '.join(f'{s * 1e3:g} ms' for s in self.steps)}; "
            f"amplitudes within {self.rel:.0%}, fractions within {self.fraction_tol:g}"
        ]
        for name, band in self.bands.items():
            changes = ", ".join(f"{c:.2%}" for c in band["label_change_per_halving"])
            if band["determined_label_change_per_halving"] is not None:
                changes += (
                    " (determined cells: "
                    + ", ".join(
                        "-" if c is None else f"{c:.2%}"
                        for c in band["determined_label_change_per_halving"]
                    )
                    + ")"
                )
            shares = ", ".join(
                "-" if s is None else f"{s:.1%}" for s in band["within_tolerance_of_finest"]
            )
            lines.append(
                f"  {name:18s} {band['cells']:5d} cells; labels changed per halving: "
                f"{changes}; non-stationary cells within tolerance of the finest step "
                f"({band['nonstationary_cells']} at the first step): {shares}"
                + _determined_text(band)
            )
        if self.overall:
            lines.append(
                f"  {'whole map':18s} {self.overall['cells']:5d} cells; non-stationary cells "
                "within tolerance of the finest step "
                f"({self.overall['nonstationary_cells']}): "
                + ", ".join(
                    "-" if s is None else f"{s:.1%}"
                    for s in self.overall["within_tolerance_of_finest"]
                )
                + _determined_text(self.overall)
            )
        for row in self.chip_resolved or ():
            errors = [
                "-" if e is None else f"{e:+.1%}"
                for e in (
                    row["rotation_speed_amplitude_error_relative"],
                    row["depth_of_cut_amplitude_error_relative"],
                )
            ]
            lines.append(
                f"  chips resolved at ({row['omega0']:g}, {row['nu']:g}): amplitude errors "
                f"{errors[0]} (rotation speed), {errors[1]} (depth of cut); rest fraction "
                f"{row['rest_fraction']:.3f} against {row['rest_fraction_reference']:.3f}"
            )
        return "\n".join(lines)


def _determined_text(band: dict) -> str:
    if band.get("metrics_determined") is None:
        return ""
    shares = ", ".join(
        "-" if s is None else f"{s:.1%}"
        for s in band["within_tolerance_of_finest_where_determined"]
    )
    return f"; {band['metrics_determined']} with metrics determined, of which within: {shares}"


def _shares(maps, fine, cells, rel, fraction_tol):
    """Per map but the finest: the share of ``cells`` whose metrics agree with ``fine``."""
    return [  # None: no such cell
        float(np.mean(agreement(m, fine, rel, fraction_tol)[cells])) if cells.any() else None
        for m in maps[:-1]
    ]


def compare(
    maps: list[xr.Dataset],
    model: str,
    rel: float = AMPLITUDE_TOLERANCE,
    fraction_tol: float = FRACTION_TOLERANCE,
    perturbed: xr.Dataset | None = None,
):
    """The report for ``maps`` of one model, coarsest step first.

    ``perturbed``: the first map's sweep with the kick perturbed, which says in which
    cells the model determines the metrics (the module docstring), or None.
    """
    steps = [float(m.attrs["solver_dt"]) for m in maps]
    fine = maps[-1]
    stationary = LABEL_CODES["stationary"]
    report = ConvergenceReport(model, steps, rel, fraction_tol)
    moving_anywhere = (maps[0].label.values != stationary) & (fine.label.values != stationary)
    settled = None  # the cells whose metrics the perturbed kick leaves within tolerance
    if perturbed is not None:
        settled = agreement(maps[0], perturbed, rel, fraction_tol)

    def determined_part(cells):
        if settled is None:
            return {}
        return {
            "metrics_determined": int((cells & settled).sum()),
            "within_tolerance_of_finest_where_determined": _shares(
                maps, fine, cells & settled, rel, fraction_tol
            ),
        }

    report.overall = {
        "cells": int(moving_anywhere.size),
        "nonstationary_cells": int(moving_anywhere.sum()),
        "within_tolerance_of_finest": _shares(maps, fine, moving_anywhere, rel, fraction_tol),
        **determined_part(moving_anywhere),
    }
    for name, mask in bands(maps[0]).items():
        changes = [
            float(np.mean(a.label.values[mask] != b.label.values[mask])) if mask.any() else 0.0
            for a, b in zip(maps[:-1], maps[1:], strict=True)
        ]
        determined_changes = None
        if "determined" in maps[0]:
            decided = mask & (maps[0].determined.values != UNDETERMINED)
            determined_changes = [
                float(np.mean(a.label.values[decided] != b.label.values[decided]))
                if decided.any()
                else None
                for a, b in zip(maps[:-1], maps[1:], strict=True)
            ]
        moving = mask & moving_anywhere
        report.bands[name] = {
            "cells": int(mask.sum()),
            "nonstationary_cells": int(moving.sum()),
            "label_change_per_halving": changes,
            "determined_label_change_per_halving": determined_changes,
            "within_tolerance_of_finest": _shares(maps, fine, moving, rel, fraction_tol),
            **determined_part(moving),
        }
    return report


# oscillating points of the improved model's band 2 <= ω0 < 3.74: with axial rest at
# several feeds, and two small limit cycles next to the boundary
CHIP_POINTS = ((2.2, 2.0), (2.5, 0.5), (3.0, 1.0), (3.6, 0.3), (3.6, 0.6), (3.7, 1.0), (3.7, 2.0))


def chip_resolved_errors(dt: float, points=CHIP_POINTS, refinement: int = 64) -> list[dict]:
    """The improved law at step ``dt`` (its default model) against its full sawtooth.

    The reference runs at dt / ``refinement`` with every row's exact step mean
    (``chip_cutoff = resolved_chip_steps = 0``): some 50-600 steps per chip of the outer
    row. What it measures is what the default's cutoff leaves out (rows breaking chips
    faster than ``chip_cutoff`` act by their mean force), not a step's error. Per
    point: the relative error of both amplitudes and the difference of the rest fraction.
    """
    from .solver import simulate_point

    rows = []
    for omega0, nu in points:
        _, coarse = simulate_point(omega0, nu, "improved", dt=dt, early_stop=False)
        _, fine = simulate_point(omega0, nu, "improved", dt=dt / refinement,
                                 resolved_chip_steps=0.0, chip_cutoff=0.0,
                                 early_stop=False)  # fmt: skip
        row = {"omega0": omega0, "nu": nu, "reference_dt_s": dt / refinement}
        for name in ("rotation_speed", "depth_of_cut"):
            a = coarse[f"{name}_max"] - coarse[f"{name}_min"]
            b = fine[f"{name}_max"] - fine[f"{name}_min"]
            # None where either run has no amplitude (it settled, or it failed)
            error = a / b - 1.0 if b > 0 else None
            row[f"{name}_amplitude_error_relative"] = (
                error if error is not None and np.isfinite(error) else None
            )
        row["rest_fraction"] = coarse["rest_fraction"]
        row["rest_fraction_reference"] = fine["rest_fraction"]
        rows.append(row)
    return rows


def write_report(reports: list[ConvergenceReport], path: Path) -> Path:
    """All models' reports as one JSON file (written whole, then renamed)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps([r.as_dict() for r in reports], indent=2) + "\n")
    tmp.replace(path)
    return path


def compare_statistics(coarse: xr.Dataset, fine: xr.Dataset) -> dict:
    """Two maps with the stick band's stage, at dt and at dt/2 (their long runs at dt and
    dt/2, and at dt/2 and dt/4), per band of the plane:

    * ``determined_changed``: cells the coarse map calls determined (or presumed) whose
      label the fine map changes (the first halving, every kind of motion);
    * ``irregular_changed_at_quarter_step``: of the coarse map's determined irregular
      cells, those whose label from the long run at dt/4 (the fine map's second) differs
      from the coarse map's (the second halving; the first agrees by the rule itself);
    * ``fractions_agree_at_quarter_step``: of those cells, the share whose stick, rest
      and off-bottom fractions at dt and dt/4 have overlapping intervals.
    """
    from .irregular import IRREGULAR
    from .labels import statistical_labels

    def pair(ds, name, suffix=""):
        return ds[f"long_run_{name}{suffix}"].values, ds[f"long_run_{name}_interval{suffix}"].values

    determined = coarse.determined.values != UNDETERMINED
    irregular = determined & (coarse.motion.values == IRREGULAR)
    quarter, _ = statistical_labels(
        pair(fine, "stick_fraction", "_half_step"),
        pair(fine, "off_bottom_fraction", "_half_step"),
        fine.attrs.get("statistics_event_threshold", 0.01),
    )
    agree = np.ones(irregular.shape, bool)
    with np.errstate(invalid="ignore"):
        for name in ("stick_fraction", "rest_fraction", "off_bottom_fraction"):
            (m, h), (m4, h4) = pair(coarse, name), pair(fine, name, "_half_step")
            agree &= np.abs(m - m4) <= h + h4
    fine_examined = fine.motion.values == IRREGULAR
    out = {}
    for band, mask in bands(coarse).items():
        cells = mask & determined
        kept = mask & irregular & fine_examined
        out[band] = {
            "determined": int(cells.sum()),
            "determined_changed": int((cells & (coarse.label.values != fine.label.values)).sum()),
            "determined_irregular": int((mask & irregular).sum()),
            "irregular_compared_at_quarter_step": int(kept.sum()),
            "irregular_changed_at_quarter_step": int(
                (kept & (quarter != coarse.label.values)).sum()
            ),
            "fractions_agree_at_quarter_step": float(agree[kept].mean()) if kept.any() else None,
        }
    return out
