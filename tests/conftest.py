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


# the kernels the fast tier (make test: the tests not marked slow) compiles, each costing
# 10-60 s from an empty cache: each law's default, and the original law's delay formulation
# and RK4 coarse steps (numerics.cache.cache_key, without the digest)
FAST_KERNELS = (
    "original/linear_acceleration/surface",
    "improved-sawtooth/linear_acceleration/surface",
    "original/linear_acceleration/delay",
    "original/linear_acceleration/surface/coarse-rk4",
)


@pytest.fixture(autouse=True)
def _fast_tier_kernels(request, monkeypatch):
    """A test not marked slow fails if it builds a simulator of another kernel (in this
    process, outside the fixtures of a wider scope): mark it ``@pytest.mark.slow``."""
    if request.node.get_closest_marker("slow") is not None:
        yield
        return
    from drillsweep import solver
    from drillsweep.numerics.cache import cache_key

    built, others = solver.kernel_for, []

    def kernel_for(*args, **kwargs):
        dispatcher = built(*args, **kwargs)
        variant = cache_key(dispatcher).rsplit("/", 1)[0]
        if variant not in FAST_KERNELS:
            others.append(variant)
        return dispatcher

    monkeypatch.setattr(solver, "kernel_for", kernel_for)
    yield
    if others:
        pytest.fail(
            f"the kernel {others[0]} is not one of the fast tier's (conftest.FAST_KERNELS): "
            "mark the test @pytest.mark.slow",
            pytrace=False,
        )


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
