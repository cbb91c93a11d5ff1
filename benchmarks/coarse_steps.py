"""Coarse steps in smooth phases (``solver.coarse_steps``): what they save, what they change.

Two measurements, each compared within one run of this script:

* the kernel, original law, both depth-of-cut formulations, at the point of each label
  of ``kernel_floor.REGIMES``, early stop off (every run takes its 60 s): seconds per
  run with steps of dt only and with coarse steps of ``COARSE`` dt, timed in alternating
  rounds, best of ``ROUNDS``; the share of the run the coarse steps covered;
* the default map of the original model (``conf/grid/default.yaml``), at the default
  settings (label check included) and with ``solver.coarse_steps=COARSE``: wall time,
  kernel steps, the cells whose label differs (split by whether the check calls them
  determined in both maps), and, over the cells both call determined and oscillating,
  the share whose amplitudes agree within 3 % and whose stick and rest fractions agree
  within 0.03 (``checks.same_motion``, the tolerance ``drillsweep convergence`` uses).

The improved law takes no coarse steps (docs/model.md), so it is not measured here.
"""

import sys
import tempfile
import time

import numpy as np
import xarray as xr
from kernel_floor import REGIMES
from report import timed_sweep, write_section

from drillsweep.checks import AMPLITUDES, FRACTIONS, same_motion
from drillsweep.labels import OSCILLATING
from drillsweep.outputs import METRIC_INDEX
from drillsweep.solver import Simulator, SolverOptions

COARSE = 4
ROUNDS = 15
DETERMINED = (1, 2)  # determined or presumed determined (checks.py)


def _kernel_seconds(sim, point) -> float:
    start = sim.kernel_seconds
    sim.run(*point)
    return sim.kernel_seconds - start


def kernel_cases() -> dict:
    cases = {}
    for formulation in ("surface", "delay"):
        for regime, point in REGIMES["original"].items():
            sims = {}
            for m in (1, COARSE):
                options = SolverOptions(coarse_steps=m, depth_of_cut=formulation, early_stop=False)
                sims[m] = Simulator(options=options)
            for sim in sims.values():
                sim.run(*point)  # compile or load, warm up
            best = {m: np.inf for m in sims}
            for _ in range(ROUNDS):
                for m, sim in sims.items():
                    best[m] = min(best[m], _kernel_seconds(sim, point))
            result = sims[COARSE].run(*point)
            cases[f"{formulation}/{regime}"] = {
                "point": list(point),
                "seconds_fine": best[1],
                "seconds_coarse": best[COARSE],
                "time_ratio_coarse_to_fine": best[COARSE] / best[1],
                "coarse_fraction": float(result.metrics[METRIC_INDEX["coarse_fraction"]]),
            }
    return cases


def default_map() -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        timed_sweep(tmp, "warm", "model=original", "grid.n_omega0=2", "grid.n_nu=2",
                    f"solver.coarse_steps={COARSE}")  # fmt: skip
        wall = {
            1: timed_sweep(tmp, "fine", "model=original"),
            COARSE: timed_sweep(tmp, "coarse", "model=original", f"solver.coarse_steps={COARSE}"),
        }
        with (
            xr.open_dataset(f"{tmp}/fine_original.nc") as fine,
            xr.open_dataset(f"{tmp}/coarse_original.nc") as coarse,
        ):
            differs = fine.label.values != coarse.label.values
            determined = np.isin(fine.determined.values, DETERMINED) & np.isin(
                coarse.determined.values, DETERMINED
            )
            oscillating = determined & (fine.label.values == OSCILLATING) & ~differs
            names = (*AMPLITUDES, *FRACTIONS)
            same = same_motion(
                {n: coarse[n].values for n in names}, {n: fine[n].values for n in names}
            )
            return {
                "grid": "conf/grid/default.yaml",
                "cells": int(fine.label.size),
                "wall_seconds_fine": wall[1],
                "wall_seconds_coarse": wall[COARSE],
                "wall_ratio": wall[COARSE] / wall[1],
                "labels_changed": int(differs.sum()),
                "labels_changed_in_cells_determined_in_both": int((differs & determined).sum()),
                "oscillating_determined_cells": int(oscillating.sum()),
                "same_motion_share": float(same[oscillating].mean()),
                "steps_ratio": float(coarse.steps.sum() / fine.steps.sum()),
            }


def main() -> None:
    started = time.perf_counter()
    results = {"coarse_steps": COARSE, "kernel": kernel_cases(), "default_map": default_map()}
    results["seconds"] = time.perf_counter() - started
    print(f"coarse steps of {COARSE} dt, original law: kernel time against steps of dt only")
    for name, case in results["kernel"].items():
        print(
            f"  {name:34s} {case['time_ratio_coarse_to_fine']:.2f} "
            f"(coarse over {case['coarse_fraction']:.0%} of the run)"
        )
    entry = results["default_map"]
    print(
        f"default map: {entry['wall_seconds_coarse']:.1f} s against "
        f"{entry['wall_seconds_fine']:.1f} s; {entry['labels_changed']} labels changed "
        f"({entry['labels_changed_in_cells_determined_in_both']} determined in both); "
        f"same motion in {entry['same_motion_share']:.1%} of "
        f"{entry['oscillating_determined_cells']} determined oscillating cells"
    )
    if len(sys.argv) > 1:
        write_section(sys.argv[1], "coarse_steps", results)


if __name__ == "__main__":
    main()
