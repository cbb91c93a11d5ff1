"""The settled-motion stop over the default maps: what it saves, and what it changes.

Sweeps the default map (``conf/grid/default.yaml``) of both models twice in one run of
this script, without the label check (it would rerun cells): once at the default
settings, once with ``solver.settle_stop=false`` (the perturbation's early stop stays on
in both). Records the steps and wall time each takes, the cells whose label differs
(none may), and for every map variable the largest change, absolute and relative, over
the cells the stop ended early.
"""

import sys
import tempfile

import numpy as np
import xarray as xr
from report import timed_sweep, write_section

MODELS = ("original", "improved")
SKIPPED = ("label", "status", "determined", "steps", "inferred", "linear_growth_rate")


def _sweep(tmp: str, name: str, *overrides: str) -> float:
    return timed_sweep(tmp, name, "model=" + ",".join(MODELS), "check.labels=off", *overrides)


def _changes(settled: xr.Dataset, full: xr.Dataset) -> dict:
    stopped = settled.steps.values < full.steps.values
    out = {}
    for name, variable in full.data_vars.items():
        if name in SKIPPED or variable.dtype.kind != "f":
            continue
        a, b = settled[name].values[stopped], variable.values[stopped]
        change = np.abs(a - b)
        with np.errstate(invalid="ignore", divide="ignore"):
            relative = np.where(b != 0.0, change / np.abs(b), 0.0)
        out[name] = {
            "unit": variable.attrs.get("units", ""),
            "largest_change": float(np.nanmax(change, initial=0.0)),
            "largest_relative_change": float(np.nanmax(relative, initial=0.0)),
        }
    return out


def run() -> dict:
    results = {"grid": "conf/grid/default.yaml", "models": {}}
    with tempfile.TemporaryDirectory() as tmp:
        # the first sweep compiles (or loads) the kernels; time a second of the same
        _sweep(tmp, "warm", "grid.n_omega0=2", "grid.n_nu=2")
        results["settled_wall_seconds"] = _sweep(tmp, "settled")
        results["full_wall_seconds"] = _sweep(tmp, "full", "solver.settle_stop=false")
        results["time_ratio"] = results["settled_wall_seconds"] / results["full_wall_seconds"]
        for model in MODELS:
            with (
                xr.open_dataset(f"{tmp}/settled_{model}.nc") as settled,
                xr.open_dataset(f"{tmp}/full_{model}.nc") as full,
            ):
                stopped = settled.steps.values < full.steps.values
                results["models"][model] = {
                    "cells": int(full.label.size),
                    "labels_changed": int(np.sum(settled.label.values != full.label.values)),
                    "cells_stopped_by_settling": int(stopped.sum()),
                    "steps_ratio": float(settled.steps.sum() / full.steps.sum()),
                    "mean_end_of_settled_runs_s": float(
                        settled.steps.values[stopped].mean() * settled.attrs["solver_dt"]
                        if stopped.any()
                        else 0.0
                    ),
                    "largest_changes": _changes(settled, full),
                }
    return results


def main() -> None:
    results = run()
    print(
        f"default maps, both models: settled stop {results['settled_wall_seconds']:.1f} s, "
        f"without {results['full_wall_seconds']:.1f} s ({results['time_ratio']:.0%})"
    )
    for model, entry in results["models"].items():
        print(
            f"  {model}: {entry['labels_changed']} labels changed, "
            f"{entry['cells_stopped_by_settling']} runs stopped by settling, "
            f"steps {entry['steps_ratio']:.0%} of the full runs'"
        )
        for name, change in entry["largest_changes"].items():
            print(
                f"    {name}: {change['largest_change']:.3g} {change['unit']} "
                f"({change['largest_relative_change']:.2%})"
            )
    if len(sys.argv) > 1:
        write_section(sys.argv[1], "early_stop", results)


if __name__ == "__main__":
    main()
