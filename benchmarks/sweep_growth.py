"""How sweep time grows with the number of grid points and with the run duration.

Each case maps a fresh run directory with 2 workers (after a warm-up that fills
numba's cache and starts the workers) and reports the wall time and the time per
point; linear growth shows as a constant time per point across grid sizes, and as a
time per simulated second that does not grow with the duration. A least-squares line
wall = fixed + slope × size is fitted to each series; the fixed part is the sweep's
start-up (planning, dispatching the first tiles, writing the map), and the largest
relative residual of the line says how linear the rest is.
"""

import sys
import tempfile
from pathlib import Path

import numpy as np
from hydra import compose, initialize_config_dir
from report import write_section

from drillsweep.config import CONFIG_DIR
from drillsweep.sweep import execute, sweep_spec


def _time(tmp: Path, name: str, overrides) -> tuple[float, int]:
    with initialize_config_dir(config_dir=str(CONFIG_DIR), version_base=None):
        cfg = compose(
            "config",
            overrides=[
                "model=original",
                "parallel.n_jobs=2",
                "parallel.progress=false",
                f"output.run_dir={tmp}/{name}",
                *overrides,
            ],
        )
    spec = sweep_spec(cfg)
    _, summary = execute(spec)
    return summary.wall_seconds, spec.n_points


def run() -> dict:
    out = {"grid": [], "duration": []}
    with tempfile.TemporaryDirectory() as tmp:
        _time(Path(tmp), "warm", ["grid.n_omega0=4", "grid.n_nu=2"])
        for n_nu in (12, 24, 48):  # 240, 480, 960 points over the default window
            seconds, points = _time(
                Path(tmp), f"g{n_nu}", ["grid.n_omega0=20", f"grid.n_nu={n_nu}"]
            )
            out["grid"].append(
                {"points": points, "wall_seconds": seconds, "ms_per_point": 1e3 * seconds / points}
            )
        for duration in (30.0, 60.0, 120.0):
            seconds, points = _time(
                Path(tmp),
                f"d{duration:g}",
                [
                    "grid.n_omega0=20",
                    "grid.n_nu=12",
                    f"solver.duration={duration}",
                    f"solver.window={duration / 3}",
                    "solver.early_stop=false",
                ],
            )
            out["duration"].append(
                {
                    "duration_s": duration,
                    "points": points,
                    "wall_seconds": seconds,
                    "ms_per_simulated_second_per_point": 1e3 * seconds / points / duration,
                }
            )
    out["grid_fit"] = _line(
        [r["points"] for r in out["grid"]], [r["wall_seconds"] for r in out["grid"]], "point"
    )
    # per point, so that the slope is the cost of one simulated second of one run
    out["duration_fit"] = _line(
        [r["duration_s"] for r in out["duration"]],
        [r["wall_seconds"] / r["points"] for r in out["duration"]],
        "simulated_second_per_point",
    )
    return out


def _line(sizes, walls, unit: str) -> dict:
    """Least-squares wall = fixed + slope × size, and its largest relative residual."""
    sizes = np.asarray(sizes, dtype=float)
    walls = np.asarray(walls, dtype=float)
    slope, fixed = np.polyfit(sizes, walls, 1)
    residual = np.max(np.abs(fixed + slope * sizes - walls) / walls)
    return {
        "fixed_seconds": float(fixed),
        f"seconds_per_{unit}": float(slope),
        "max_relative_residual": float(residual),
    }


def main() -> None:
    results = run()
    for row in results["grid"]:
        seconds, per_point = row["wall_seconds"], row["ms_per_point"]
        print(f"{row['points']:4d} points: {seconds:.2f} s, {per_point:.1f} ms/point")
    for row in results["duration"]:
        print(
            f"duration {row['duration_s']:5.0f} s: {row['wall_seconds']:.2f} s, "
            f"{row['ms_per_simulated_second_per_point']:.3f} ms per simulated s per point"
        )
    for name, unit in (
        ("grid_fit", "point"),
        ("duration_fit", "simulated second of one point"),
    ):
        fit = results[name]
        slope = next(v for k, v in fit.items() if k.startswith("seconds_per_"))
        print(
            f"{name}: {fit['fixed_seconds']:.2f} s + {1e3 * slope:.3f} ms per {unit}, "
            f"largest residual {fit['max_relative_residual']:.1%}"
        )
    if len(sys.argv) > 1:
        write_section(sys.argv[1], "sweep_growth", results)


if __name__ == "__main__":
    main()
