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

Both again for the higher-order coarse steps (``solver.coarse_method=rk4``, of up to
``RK4_COARSE`` dt), by default only before a run's first contact event, and with
``solver.coarse_after_events=true`` after it too (``HIGHER_ORDER``, section
``higher_order``), for both laws: the improved law takes these where its rows act by
their mean force. The improved law takes no coarse steps of the linear acceleration
method (docs/model.md), so those are measured for the original law only.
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
from drillsweep.laws import make_law
from drillsweep.outputs import METRIC_INDEX
from drillsweep.solver import Simulator, SolverOptions

COARSE = 4
RK4_COARSE = 8
# the higher-order variants: (name, solver overrides)
HIGHER_ORDER = (
    ("rk4", {"coarse_steps": RK4_COARSE, "coarse_method": "rk4"}),
    (
        "rk4_after_events",
        {"coarse_steps": RK4_COARSE, "coarse_method": "rk4", "coarse_after_events": True},
    ),
)
ROUNDS = 15
DETERMINED = (1, 2)  # determined or presumed determined (checks.py)


def _kernel_seconds(sim, point) -> float:
    start = sim.kernel_seconds
    sim.run(*point)
    return sim.kernel_seconds - start


def kernel_cases(model="original", coarse_options=None) -> dict:
    """Kernel time with coarse steps (``coarse_options``, default: the linear acceleration
    method's of COARSE dt) against steps of dt only, at each regime of the model."""
    coarse_options = coarse_options or {"coarse_steps": COARSE}
    cases = {}
    for formulation in ("surface", "delay"):
        for regime, point in REGIMES[model].items():
            law = make_law(model)
            base = {"depth_of_cut": formulation, "early_stop": False}
            sims = {
                "fine": Simulator(law=law, options=SolverOptions(**base)),
                "coarse": Simulator(law=law, options=SolverOptions(**base, **coarse_options)),
            }
            for sim in sims.values():
                sim.run(*point)  # compile or load, warm up
            best = {m: np.inf for m in sims}
            for _ in range(ROUNDS):
                for m, sim in sims.items():
                    best[m] = min(best[m], _kernel_seconds(sim, point))
            result = sims["coarse"].run(*point)
            fine_label = sims["fine"].run(*point).label
            cases[f"{formulation}/{regime}"] = {
                "point": list(point),
                "seconds_fine": best["fine"],
                "seconds_coarse": best["coarse"],
                "time_ratio_coarse_to_fine": best["coarse"] / best["fine"],
                "coarse_fraction": float(result.metrics[METRIC_INDEX["coarse_fraction"]]),
                "same_label": bool(result.label == fine_label),
            }
    return cases


def default_map(model="original", overrides=None) -> dict:
    """The default map with coarse steps (``overrides``, default: the linear acceleration
    method's of COARSE dt) against steps of dt only, one after the other."""
    overrides = overrides or [f"solver.coarse_steps={COARSE}"]
    with tempfile.TemporaryDirectory() as tmp:
        timed_sweep(tmp, "warm", f"model={model}", "grid.n_omega0=2", "grid.n_nu=2", *overrides)
        wall = {
            "fine": timed_sweep(tmp, "fine", f"model={model}"),
            "coarse": timed_sweep(tmp, "coarse", f"model={model}", *overrides),
        }
        with (
            xr.open_dataset(f"{tmp}/fine_{model}.nc") as fine,
            xr.open_dataset(f"{tmp}/coarse_{model}.nc") as coarse,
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
                "overrides": list(overrides),
                "wall_seconds_fine": wall["fine"],
                "wall_seconds_coarse": wall["coarse"],
                "wall_ratio": wall["coarse"] / wall["fine"],
                "labels_changed": int(differs.sum()),
                "labels_changed_in_cells_determined_in_both": int((differs & determined).sum()),
                "oscillating_determined_cells": int(oscillating.sum()),
                "same_motion_share": float(same[oscillating].mean()),
                "steps_ratio": float(coarse.steps.sum() / fine.steps.sum()),
            }


def main() -> None:
    started = time.perf_counter()
    results = {"coarse_steps": COARSE, "kernel": kernel_cases(), "default_map": default_map()}
    higher = {}
    for name, options in HIGHER_ORDER:
        overrides = [f"solver.{key}={str(value).lower()}" for key, value in options.items()]
        higher[name] = {
            "solver": options,
            **{
                model: {
                    "kernel": kernel_cases(model, options),
                    "default_map": default_map(model, overrides),
                }
                for model in ("original", "improved")
            },
        }
    results["higher_order"] = higher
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
    for name, variant in results["higher_order"].items():
        for model in ("original", "improved"):
            print(f"{name} ({variant['solver']}), {model} law: kernel time against steps of dt")
            for case_name, case in variant[model]["kernel"].items():
                print(
                    f"  {case_name:34s} {case['time_ratio_coarse_to_fine']:.2f} "
                    f"(coarse over {case['coarse_fraction']:.0%} of the run; same label: "
                    f"{case['same_label']})"
                )
            entry = variant[model]["default_map"]
            print(
                f"  default map: {entry['wall_seconds_coarse']:.1f} s against "
                f"{entry['wall_seconds_fine']:.1f} s; {entry['labels_changed']} labels changed "
                f"({entry['labels_changed_in_cells_determined_in_both']} determined in both)"
            )
    if len(sys.argv) > 1:
        write_section(sys.argv[1], "coarse_steps", results)


if __name__ == "__main__":
    main()
