"""The up-front memory check (drillsweep/sweep/plan.py): what it counts against what a
sweep's process holds, and grids that do not fit refused before any work."""

import gc
import subprocess
import sys
import tracemalloc

import numpy as np
import pytest
from conftest import FAST, outputs

from drillsweep import ParameterError
from drillsweep.config import compose_config
from drillsweep.outputs import N_METRICS
from drillsweep.storage import TileResult
from drillsweep.sweep import plan, run, sweep_spec


def quiet_tile(physics, omega0, nu, indices):
    """A tile of stationary cells without a simulation: what a sweep's process keeps of
    its results and map does not depend on the numbers in them."""
    metrics = np.zeros((indices.size, N_METRICS))
    return TileResult(indices, np.zeros(indices.size, np.int8), metrics, 0.0, "test-host")


def _peak_of_a_sweep(tmp_path, n: int, overrides) -> tuple[float, object]:
    """(the peak of the arrays tracemalloc sees while a sweep of n x n points runs, its
    spec); tracing is on."""
    cfg = compose_config(
        *FAST, f"grid.n_omega0={n}", f"grid.n_nu={n}", *overrides, *outputs(tmp_path, f"m{n}")
    )
    spec = sweep_spec(cfg)
    gc.collect()
    tracemalloc.reset_peak()
    before, _ = tracemalloc.get_traced_memory()
    stability_map, _, _ = run(cfg, spec=spec)
    _, peak = tracemalloc.get_traced_memory()
    assert stability_map.label.size == spec.n_points
    return peak - before, spec


@pytest.mark.slow  # the linear theory's rate at 50 000 points, thrice
@pytest.mark.parametrize(
    "overrides",
    [
        ("check.labels=off",),
        ("check.labels=off", "grid.refine=3"),
        ("check.labels=all",),
    ],
    ids=["plain", "refined", "checked"],
)
def test_the_count_bounds_the_measured_peak_of_a_sweeps_arrays(tmp_path, monkeypatch, overrides):
    # the tiles are stood in for (quiet_tile), the label check's reruns too; the sweep
    # runs once on a small grid first, so that what it imports is not counted
    monkeypatch.setattr("drillsweep.sweep.runner.run_tile", quiet_tile)
    tracemalloc.start()
    try:
        _peak_of_a_sweep(tmp_path / "warm", 10, overrides)
        small, _ = _peak_of_a_sweep(tmp_path / "small", 100, overrides)
        large, spec = _peak_of_a_sweep(tmp_path / "large", 200, overrides)
    finally:
        tracemalloc.stop()
    per_point = plan.bytes_per_point(spec)
    measured_per_point = (large - small) / (200**2 - 100**2)
    print(f"{overrides}: {measured_per_point:.0f} bytes a point measured, {per_point} counted")
    assert measured_per_point <= per_point <= 1.5 * measured_per_point
    assert large <= plan.FIXED_BYTES + spec.n_points * per_point  # in all, too


def test_a_grid_that_does_not_fit_is_refused_with_what_it_needs(composer):
    with pytest.raises(ParameterError) as error:
        sweep_spec(composer("grid.n_omega0=100000", "grid.n_nu=100000"))
    message = str(error.value)
    assert message.startswith("grid.n_nu x grid.n_omega0 = '100000 x 100000' [points]")
    assert "needs" in message and "TiB" in message and "points fit, e.g. grid.n_nu" in message
    side = int(message.rsplit("= ", 1)[1])
    fits = sweep_spec(composer(f"grid.n_omega0={side}", f"grid.n_nu={side}"))  # it does fit
    assert fits.n_points == side * side


def test_the_refusal_comes_from_the_count_not_from_a_failed_allocation(composer):
    spec = sweep_spec(composer("grid.n_omega0=1000", "grid.n_nu=1000"))
    need = plan.FIXED_BYTES + spec.n_points * plan.bytes_per_point(spec)
    plan.check_memory(spec, need / plan.MEMORY_SHARE)  # exactly fits
    with pytest.raises(ParameterError, match="needs"):
        plan.check_memory(spec, 0.99 * need / plan.MEMORY_SHARE)


def test_the_command_line_refuses_a_huge_grid_in_one_line_with_exit_2(tmp_path):
    command = [sys.executable, "-m", "drillsweep", "grid.n_omega0=100000", "grid.n_nu=100000"]
    done = subprocess.run(
        [*command, *outputs(tmp_path, "huge")], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 2
    assert done.stderr.strip().count("\n") == 0 and "Traceback" not in done.stderr
    assert "needs" in done.stderr and not list(tmp_path.glob("runs-huge/*/tile-*"))
