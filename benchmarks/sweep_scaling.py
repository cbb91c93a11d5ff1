"""Sweep throughput: points per second with 1 and 2 workers on the same tiles.

Both runs compute the same grid from scratch (separate run directories), after a
warm-up that fills numba's cache, and report points per second, their ratio, and the
share of wall time spent outside the compiled kernel (1 − kernel time / (wall × workers)).
"""

import sys
import tempfile
from pathlib import Path

from hydra import compose, initialize_config_dir
from report import write_section

from drillsweep.config import CONFIG_DIR
from drillsweep.sweep import execute, sweep_spec

GRID = ["grid.n_omega0=48", "grid.n_nu=40"]  # 1920 points over the default window


def _spec(tmp: Path, n_jobs: int, name: str, extra=()):
    with initialize_config_dir(config_dir=str(CONFIG_DIR), version_base=None):
        cfg = compose(
            "config",
            overrides=[
                *GRID,
                "model=original",
                f"parallel.n_jobs={n_jobs}",
                "parallel.tile_size=32",
                "parallel.progress=false",
                f"output.run_dir={tmp}/{name}",
                *extra,
            ],
        )
    return sweep_spec(cfg)


def run() -> dict:
    results = {"grid_points": None, "workers": {}}
    with tempfile.TemporaryDirectory() as tmp:
        execute(_spec(Path(tmp), 2, "warm", ["grid.n_omega0=4", "grid.n_nu=2"]))
        for n_jobs in (1, 2):
            spec = _spec(Path(tmp), n_jobs, f"w{n_jobs}")
            _, summary = execute(spec)
            results["grid_points"] = spec.n_points
            results["workers"][str(n_jobs)] = {
                "points_per_second": summary.computed_points / summary.wall_seconds,
                "wall_seconds": summary.wall_seconds,
                "share_outside_kernel": 1
                - summary.kernel_seconds / (summary.wall_seconds * n_jobs),
            }
    one, two = results["workers"]["1"], results["workers"]["2"]
    results["speedup_2_over_1"] = two["points_per_second"] / one["points_per_second"]
    return results


def main() -> None:
    results = run()
    for n, r in results["workers"].items():
        print(
            f"{n} worker(s): {r['points_per_second']:.1f} points/s, "
            f"{r['share_outside_kernel']:.1%} of the time outside the kernel"
        )
    print(f"2 workers / 1 worker: {results['speedup_2_over_1']:.2f}x (target >= 1.8)")
    if len(sys.argv) > 1:
        write_section(sys.argv[1], "sweep_scaling", results)


if __name__ == "__main__":
    main()
