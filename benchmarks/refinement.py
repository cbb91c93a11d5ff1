"""Adaptive refinement against the full grid: the Fig. 5 maps both ways, and a fine map.

Runs, in one process after another and in one run of this script (so that the ratios
compare like with like on a noisy host):

* ``python -m drillsweep -m +experiment=fig5 model=original,improved`` (200 × 200, the
  default label check), with fresh tiles, timed from start to exit;
* the same with ``grid.refine=3`` (a lattice of every 8th row and column first), with
  fresh tiles of its own, timed the same way;
* the original model at 1000 × 1000 with ``grid.refine=5`` and no label check.

It records the wall times and their ratio, the cells whose label differs between the
refined and the full maps, the share of cells simulated, and for the fine map the
columns by which its stationary boundary misses the linear theory's, row by row.
"""

import sys
import tempfile

import numpy as np
import xarray as xr
from report import timed_sweep, write_section

MODELS = ("original", "improved")
LEVELS = 3
FINE_N, FINE_LEVELS = 1000, 5


def _edge_miss(stability_map: xr.Dataset) -> int:
    """Largest number of columns between the first cell of the stationary region that
    reaches the right edge and the linear theory's first stable cell, over the rows."""
    ds = stability_map.transpose("nu", "omega0")
    stationary = ds.label.values == 0
    stable = ds.linear_growth_rate.values < 0
    worst = 0
    for row_stationary, row_stable in zip(stationary, stable, strict=True):
        first = [len(row) - int(np.argmin(row[::-1])) if not row.all() else 0
                 for row in (row_stationary, row_stable)]  # fmt: skip
        worst = max(worst, abs(first[0] - first[1]))
    return worst


def run() -> dict:
    fig5 = ("+experiment=fig5", "model=" + ",".join(MODELS))
    results = {"levels": LEVELS, "models": {}}
    with tempfile.TemporaryDirectory() as tmp:
        results["full_wall_seconds"] = timed_sweep(tmp, "full", *fig5)
        results["refined_wall_seconds"] = timed_sweep(
            tmp, "refined", *fig5, f"grid.refine={LEVELS}"
        )
        results["time_ratio"] = results["refined_wall_seconds"] / results["full_wall_seconds"]
        for model in MODELS:
            with (
                xr.open_dataset(f"{tmp}/full_{model}.nc") as full,
                xr.open_dataset(f"{tmp}/refined_{model}.nc") as refined,
            ):
                differ = int(np.sum(full.label.values != refined.label.values))
                results["models"][model] = {
                    "cells": int(full.label.size),
                    "cells_differing": differ,
                    "share_differing": differ / full.label.size,
                    "share_simulated": float(np.mean(refined.inferred.values == 0)),
                }
        fine = (
            "model=original",
            f"grid.n_omega0={FINE_N}",
            f"grid.n_nu={FINE_N}",
            f"grid.refine={FINE_LEVELS}",
            "check.labels=off",
        )
        wall = timed_sweep(tmp, "fine", *fine)
        with xr.open_dataset(f"{tmp}/fine_original.nc") as fine_map:
            results["fine"] = {
                "grid": f"{FINE_N} x {FINE_N}",
                "levels": FINE_LEVELS,
                "wall_seconds": wall,
                "share_simulated": float(np.mean(fine_map.inferred.values == 0)),
                "boundary_columns_from_linear": _edge_miss(fine_map),
            }
    return results


def main() -> None:
    results = run()
    print(
        f"Fig. 5 at 200 x 200, both models: full {results['full_wall_seconds']:.0f} s, "
        f"refined ({results['levels']} levels) {results['refined_wall_seconds']:.0f} s "
        f"({results['time_ratio']:.0%})"
    )
    for model, entry in results["models"].items():
        print(
            f"  {model}: {entry['cells_differing']} of {entry['cells']} cells differ "
            f"({entry['share_differing']:.2%}), {entry['share_simulated']:.0%} simulated"
        )
    fine = results["fine"]
    print(
        f"original at {fine['grid']}, {fine['levels']} levels: {fine['wall_seconds']:.0f} s, "
        f"{fine['share_simulated']:.1%} simulated, stationary boundary within "
        f"{fine['boundary_columns_from_linear']} column(s) of the linear theory's"
    )
    if len(sys.argv) > 1:
        write_section(sys.argv[1], "refinement", results)


if __name__ == "__main__":
    main()
