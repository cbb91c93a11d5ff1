"""Fixtures shared by the test modules."""

import numpy as np
import pytest

from drillsweep.config import compose_config

# a short sweep: the quick grid, 30 s runs, no progress bar
# the label check (check.labels) is tested on its own, in test_checks.py
FAST = [
    "grid=quick",
    "solver.duration=30",
    "solver.window=10",
    "parallel.progress=false",
    "check.labels=off",
]


@pytest.fixture
def composer():
    """``composer(*overrides)``: the composed configuration, as ``python -m drillsweep``."""
    return compose_config


def outputs(tmp_path, name):
    """Overrides that send a sweep's map and tiles into ``tmp_path``."""
    return [f"output.path={tmp_path}/{name}.nc", f"output.run_dir={tmp_path}/runs-{name}"]


@pytest.fixture(scope="session")
def serial_map(tmp_path_factory):
    """(map, spec) of a quick sweep of the original law on one worker."""
    from drillsweep.sweep import run

    tmp_path = tmp_path_factory.mktemp("serial")
    cfg = compose_config(*FAST, "model=original", "parallel.n_jobs=1", *outputs(tmp_path, "s"))
    stability_map, _, spec = run(cfg)
    return stability_map, spec


def speed_error(run, reference, ref_dt):
    """Largest difference of a run's rotation speed from a finer reference run's, at the
    run's stored steps (``ref_dt`` divides the run's step)."""
    stride = int(round(float(run.time[1]) / ref_dt))
    return np.max(np.abs(run.rotation_speed.values - reference.rotation_speed.values[::stride]))
