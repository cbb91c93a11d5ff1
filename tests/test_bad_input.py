"""Bad input is refused before any work: one line naming the field, exit status 2.

One test per kind of bad input a new user met (the command line and the Python API),
and a property-based test over the numeric fields of the configuration: any value is
either accepted or refused with a ``ParameterError``, never another exception.
"""

import math
import os
import subprocess
import sys
import time
import warnings

import numpy as np
import pytest
from conftest import FAST
from hydra.errors import ConfigCompositionException
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import drillsweep
from drillsweep import ParameterError, plot_map, simulate, simulate_point
from drillsweep.config import GROUPS
from drillsweep.sweep import sweep_spec


def _cli(tmp_path, *overrides, timeout=60):
    command = [sys.executable, "-m", "drillsweep", *FAST, f"output.run_dir={tmp_path}/runs"]
    start = time.perf_counter()
    done = subprocess.run(
        [*command, *overrides], capture_output=True, text=True, timeout=timeout, cwd=tmp_path
    )
    return done, time.perf_counter() - start


@pytest.mark.parametrize(
    ("overrides", "field"),
    [
        (["solver.dt=100"], "solver.dt"),
        (["output.path=/tmp"], "output.path"),
        (["output.path="], "output.path"),
        (["solver.duration=1e9"], "solver.duration"),
        (["grid.omega0_min=1e-300"], "grid.omega0_min"),
        (["parallel.n_jobs=1024"], "parallel.n_jobs"),
        (["solver.kick=1e6"], "solver.kick"),
        (["parallel.address=tcp://127.0.0.1:9"], "parallel.address"),
        (["model=original_schema"], "model"),
        (["grid=grid_schema"], "grid"),
        (["parallel=dask", "parallel.address=tcp://127.0.0.1:9"], "parallel.address"),
    ],
)
def test_the_command_line_refuses_bad_input_in_one_line(tmp_path, overrides, field):
    done, seconds = _cli(tmp_path, *overrides)
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("drillsweep: invalid configuration: ")
    assert f"{field} = " in lines[0]
    assert seconds < 30
    assert not list((tmp_path).glob("runs/*/tile-*"))  # nothing was computed


@pytest.mark.parametrize(
    ("override", "named"),
    [
        ("model=model_schema", "model = 'model_schema' is invalid: allowed a preset: improved,"),
        ("+experiment=fig6", "experiment = 'fig6' is invalid: allowed a preset: fig5,"),
        ("solver.dt=abc", "solver.dt"),
        ("grid.n_omega=3", "grid.n_omega"),
    ],
)
def test_a_key_or_value_hydra_cannot_compose_is_one_line_too(tmp_path, override, named):
    done, _ = _cli(tmp_path, override)
    assert done.returncode == 2 and "Traceback" not in done.stderr
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and named in lines[0]
    assert "_schema'" not in lines[0].split("allowed")[-1]  # the internal options are not presets


def test_an_existing_file_that_is_not_a_map_is_never_overwritten(tmp_path):
    notes = tmp_path / "notes.nc"
    notes.write_text("my notes")
    done, _ = _cli(tmp_path, f"output.path={notes}")
    assert done.returncode == 2 and "output.overwrite=true" in done.stderr
    assert notes.read_text() == "my notes"


def test_a_plain_run_leaves_no_hydra_folders_and_logs_beside_its_map(tmp_path):
    done, _ = _cli(tmp_path, "model=original", "grid.n_omega0=2", "grid.n_nu=2",
                   f"output.path={tmp_path}/out/map.nc")  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "runs"]
    log = (tmp_path / "out" / "map.log").read_text()
    assert "4 points computed" in log and "map written to" in log


def test_version_and_summary(tmp_path, serial_map):
    version = subprocess.run(
        [sys.executable, "-m", "drillsweep", "--version"], capture_output=True, text=True
    )
    assert version.stdout.startswith(f"drillsweep {drillsweep.__version__} (numba ")
    stability_map, spec = serial_map
    summary = subprocess.run(
        [sys.executable, "-m", "drillsweep", "summary", str(spec.output_path)],
        capture_output=True,
        text=True,
    )
    assert summary.returncode == 0, summary.stderr
    names = stability_map.label.attrs["flag_meanings"].split()
    codes, counts = np.unique(stability_map.label.values, return_counts=True)
    for code, count in zip(codes, counts, strict=True):
        assert f"{names[code]:28s} {count:7d}" in summary.stdout


def test_the_summary_of_a_file_that_is_no_map_is_one_line(tmp_path):
    notes = tmp_path / "notes.nc"
    notes.write_text("my notes")
    done = subprocess.run(
        [sys.executable, "-m", "drillsweep", "summary", str(notes)], capture_output=True, text=True
    )
    lines = [line for line in done.stderr.splitlines() if line.strip()]
    assert done.returncode == 2 and len(lines) == 1 and "map = " in lines[0]


def test_whatever_answers_at_a_dask_address_but_a_scheduler_is_refused(monkeypatch):
    # seen on a host where a stranger listens there: distributed read a garbage frame
    # length and raised a MemoryError ("Unable to allocate 3.07 EiB")
    import dask.distributed

    from drillsweep.sweep.executors import connect

    def garbage(*args, **kwargs):
        raise MemoryError("Unable to allocate 3.07 EiB")

    monkeypatch.setattr(dask.distributed, "Client", garbage)
    with pytest.raises(ParameterError, match="parallel.address.*MemoryError"):
        connect("tcp://192.0.2.1:8786")


def test_plot_refuses_two_maps_of_one_model(tmp_path, serial_map):
    _, spec = serial_map
    done = subprocess.run(
        [sys.executable, "-m", "drillsweep", "plot", str(tmp_path / "fig"), str(spec.output_path),
         str(spec.output_path)],
        capture_output=True, text=True,
    )  # fmt: skip
    assert done.returncode == 2 and "one map per model" in done.stderr
    assert "Traceback" not in done.stderr and not list(tmp_path.glob("fig*"))


def test_presets_list_no_internal_schemas():
    done = subprocess.run(
        [sys.executable, "-m", "drillsweep", "presets"], capture_output=True, text=True
    )
    assert "model: improved, original" in done.stdout and "_schema" not in done.stdout


@pytest.mark.parametrize(
    ("call", "field"),
    [
        (lambda: simulate("6", "1"), "omega0"),
        (lambda: simulate(True, 1), "omega0"),
        (lambda: simulate(None, 1), "omega0"),
        (lambda: simulate(6.0, 1.0, drillstring="table1"), "drillstring"),
        (lambda: simulate_point(6.0, 1.0, duration=1e12), "solver.duration"),
        (lambda: simulate_point(1e-300, 1.0), "omega0"),
    ],
)
def test_the_python_api_refuses_bad_input_naming_the_field(call, field):
    start = time.perf_counter()
    with pytest.raises(ParameterError) as info:
        call()
    assert info.value.field == field and isinstance(info.value, ValueError)
    assert time.perf_counter() - start < 10


def test_plot_map_takes_a_label_a_transposed_map_and_one_column(serial_map):
    stability_map, _ = serial_map
    for variant in (
        stability_map.label,
        stability_map.transpose("omega0", "nu"),
        stability_map.isel(omega0=[0]),
    ):
        ax = plot_map(variant)
        assert ax.collections
    with pytest.raises(ParameterError, match="stability_map"):
        plot_map(stability_map.drop_vars("label"))


NUMBERS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**12), max_value=10**12),
)


def _numeric_fields(composer):
    cfg = composer(*FAST)
    fields = []
    for group in [*GROUPS, "model"]:
        for key, value in cfg[group].items():
            if isinstance(value, int | float) and not isinstance(value, bool):
                fields.append(f"{group}.{key}")
    return fields


@pytest.mark.slow  # a search of 150 examples (about 2 min)
@settings(
    max_examples=int(os.environ.get("DRILLSWEEP_HYPOTHESIS_EXAMPLES", "150")),
    deadline=None,
    derandomize=True,  # the same examples in every run: CI cannot turn red by chance
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(data=st.data())
def test_any_numeric_value_is_accepted_or_refused_with_a_parameter_error(composer, data):
    fields = _numeric_fields(composer)
    field = data.draw(st.sampled_from(fields))
    value = data.draw(NUMBERS)
    text = repr(float(value)) if isinstance(value, float) else str(value)
    if isinstance(value, float) and math.isnan(value):
        text = "nan"
    elif isinstance(value, float) and math.isinf(value):
        text = "inf" if value > 0 else "-inf"
    try:
        cfg = composer(*FAST, f"{field}={text}")
    except ConfigCompositionException:  # Hydra refuses a value of the wrong type, naming it
        return
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # of settings the configuration ignores
            sweep_spec(cfg)
    except ParameterError:
        pass


def test_a_setting_the_configuration_ignores_is_warned_about(composer):
    with pytest.warns(UserWarning, match="solver.surface_nodes_per_step = 4.0 is ignored"):
        sweep_spec(composer(*FAST, "solver.depth_of_cut=delay", "solver.surface_nodes_per_step=4"))
    with pytest.warns(UserWarning, match="solver.max_iterations = 5 is ignored"):
        sweep_spec(composer(*FAST, "solver.integrator=rk4", "solver.max_iterations=5"))
    with pytest.warns(UserWarning, match="solver.coarse_steps = 4 is ignored for model improved"):
        sweep_spec(composer(*FAST, "model=improved", "solver.coarse_steps=4"))
    with pytest.warns(UserWarning, match="solver.coarse_method = 'rk4' is ignored"):
        sweep_spec(composer(*FAST, "solver.coarse_method=rk4"))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # rk4 coarse steps are the sawtooth's too: no warning
        sweep_spec(
            composer(*FAST, "model=improved", "solver.coarse_steps=4", "solver.coarse_method=rk4")
        )
