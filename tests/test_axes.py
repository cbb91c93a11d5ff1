"""Sweep axes as data: parameter axes, the driller's plane, maps of a multirun stack."""

import math
import shutil
import subprocess
import sys
from pathlib import Path

import matplotlib
import numpy as np
import pytest
import xarray as xr
from conftest import FAST, outputs
from test_stationary import TABLE2

from drillsweep import ParameterError, open_maps, plot_map, simulate_point
from drillsweep.laws import make_law
from drillsweep.parameters import DrillString
from drillsweep.plane import to_dimensional
from drillsweep.sweep import sweep_map, sweep_spec

matplotlib.use("Agg")

# the driller's plane on a coarse grid: 0.8 kN by 20 rpm cells
COARSE_WOB_RPM = ("grid=wob_rpm", "grid.n_weight_on_bit=16", "grid.n_rotary_speed=15")
DEFAULT_GRID = {"omega0": (0.5, 0.25), "nu": (0.05, 0.05)}  # conf/grid/default.yaml

PAPER = Path(__file__).resolve().parent.parent / "results" / "paper"


def _nearest(values, x):
    return int(np.argmin(np.abs(np.asarray(values) - x)))


@pytest.mark.parametrize("model", ["original", "improved"])
def test_the_drillers_plane_holds_table2_with_the_labels_of_the_omega0_nu_plane(tmp_path, model):
    ds = sweep_map(*FAST, *COARSE_WOB_RPM, f"model={model}", *outputs(tmp_path, "w"))
    assert ds.label.dims == ("weight_on_bit", "rotary_speed")
    assert ds.weight_on_bit.attrs["units"] == "kN" and ds.rotary_speed.attrs["units"] == "rpm"
    assert ds.omega0.dims == ds.nu.dims == ("weight_on_bit", "rotary_speed")
    # every cell's (ω0, ν) drills at the cell's weight on bit and rotary speed: eq. 9's
    # weight of the law's stationary state, computed forward
    law, string = make_law(model), DrillString()
    speed, feed = to_dimensional(ds.omega0.values, ds.nu.values, string)
    rpm, wob = np.meshgrid(ds.rotary_speed.values, ds.weight_on_bit.values)
    np.testing.assert_allclose(speed, rpm * 2 * math.pi / 60, rtol=1e-14)
    for (i, j), w in np.ndenumerate(wob):
        weight = law.stationary(string, speed[i, j], feed[i, j]).weight_on_bit
        assert weight == pytest.approx(w * 1e3, rel=1e-12)
    # the cell that holds each point of Table 2 has the label of the ω0–ν plane's cell
    for nu, omega0, feed_velocity, rotation_speed in TABLE2:
        weight = law.stationary(string, rotation_speed, feed_velocity).weight_on_bit / 1e3
        cell = ds.isel(
            weight_on_bit=_nearest(ds.weight_on_bit, weight),
            rotary_speed=_nearest(ds.rotary_speed, rotation_speed * 60 / (2 * math.pi)),
        )
        centre = {
            name: start + step * round((value - start) / step)
            for (name, (start, step)), value in zip(DEFAULT_GRID.items(), (omega0, nu), strict=True)
        }
        label, _ = simulate_point(centre["omega0"], centre["nu"], model, duration=30, window=10)
        names = ds.label.attrs["flag_meanings"].split()
        assert names[int(cell.label)] == label, (omega0, nu, float(cell.omega0), float(cell.nu))
    # the driller's plane's stick-slip severity, a row of its own in the Fig. 5 figure
    from drillsweep.plots import plot_fig5

    assert ds.stick_slip_severity.attrs["units"] == "1"
    fig = plot_fig5({model: ds}, None, {model: ds})
    severity = fig.axes[2 * 2 + 0]  # third row, first panel (two columns a row)
    assert "severity" in severity.get_title()
    drawn = severity.collections[0].get_array()
    shown = np.ma.masked_invalid(ds.stick_slip_severity.values).ravel()
    assert np.ma.allequal(drawn.ravel(), shown)


def test_a_grid_below_the_wear_flats_weight_is_refused(composer):
    with pytest.raises(ParameterError, match="grid.weight_on_bit_min.*W_f"):
        sweep_spec(composer(*FAST, "grid=wob_rpm", "grid.weight_on_bit_min=7.0"))


@pytest.mark.parametrize(
    ("override", "field"),
    [
        ("+axes.model.nope=[1,2]", "axes.model.nope"),
        ("+axes.model.sawtooth=[1,2]", "axes.model.sawtooth"),  # not numeric
        ("+axes.solver.dt=3", "axes.solver.dt"),  # not a list
        ("+axes.solver.dt=[1e-3,1e-3]", "axes.solver.dt"),  # twice the same value
        ("+axes.solver.dt=[1e-3,5e-4]", "axes.solver.dt"),  # not increasing: a sorted dim
        ("+axes.solver.dt=[1e-3,-1]", "solver.dt"),  # the field's own range
        ("+axes.grid.n_nu=[2,3]", "axes"),  # not a section of the physics
    ],
)
def test_a_bad_axis_is_refused_before_any_work_naming_the_key(composer, override, field):
    with pytest.raises(ParameterError, match=field.replace(".", r"\.")):
        sweep_spec(composer(*FAST, override))


def test_a_parameter_axis_is_a_dim_with_units_and_its_slices_are_the_sweeps_of_each_value(
    tmp_path,
):
    values = [900.0, 1000.0]
    stacked = sweep_map(
        *FAST,
        "model=original",
        f"+axes.drillstring.torsional_stiffness=[{values[0]},{values[1]}]",
        *outputs(tmp_path, "axes"),
    )
    assert stacked.label.dims == ("torsional_stiffness", "nu", "omega0")
    assert stacked.torsional_stiffness.attrs["units"] == "N*m/rad"
    # Ω0 = ω0 √(K_t / I) differs between the slices: a coordinate over every dim
    assert stacked.rotation_speed.dims == ("torsional_stiffness", "nu", "omega0")
    for k, value in enumerate(values):
        alone = sweep_map(
            *FAST,
            "model=original",
            f"drillstring.torsional_stiffness={value}",
            *outputs(tmp_path, f"alone{k}"),
        )
        part = stacked.isel(torsional_stiffness=k)
        for name in ("label", "rotation_speed_amplitude", "linear_growth_rate"):
            np.testing.assert_array_equal(part[name].values, alone[name].values)
        np.testing.assert_array_equal(part.rotation_speed.values[0], alone.rotation_speed.values)


def test_a_multirun_writes_a_map_per_job_and_open_maps_stacks_them(tmp_path):
    command = [sys.executable, "-m", "drillsweep", "-m", "model.crushing_angle=120,135,150",
               *FAST, "solver.duration=10", "solver.window=5"]  # fmt: skip
    done = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    paths = sorted((tmp_path / "results" / "sweep").glob("map_improved-*.nc"))
    assert [p.name for p in paths] == [
        f"map_improved-crushing_angle-{angle}.nc" for angle in ("120.0", "135.0", "150.0")
    ]
    stacked = open_maps(str(tmp_path / "results" / "sweep" / "map_improved-*.nc"))
    assert stacked.label.dims == ("crushing_angle", "nu", "omega0")
    assert stacked.crushing_angle.values.tolist() == [120.0, 135.0, 150.0]
    assert stacked.crushing_angle.attrs["units"] == "deg"
    for angle, path in zip((120.0, 135.0, 150.0), paths, strict=True):
        with xr.open_dataset(path) as alone:
            xr.testing.assert_equal(stacked.label.sel(crushing_angle=angle).drop_vars(
                "crushing_angle"), alone.label)  # fmt: skip
    assert plot_map(stacked.sel(crushing_angle=135.0)).get_xlabel() == "ω0 = Ω0/ω_t [1]"
    assert plot_map(stacked.isel(nu=0)).get_ylabel() == "rock crushing angle ψ [deg]"
    with pytest.raises(ParameterError, match="crushing_angle=0"):
        plot_map(stacked)


def test_no_two_jobs_of_a_multirun_write_one_map(tmp_path):
    command = [sys.executable, "-m", "drillsweep", "-m", "model.crushing_angle=120,135",
               *FAST, "solver.duration=10", "solver.window=5", f"output.path={tmp_path}/one.nc",
               f"output.run_dir={tmp_path}/runs"]  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert done.returncode == 2 and "a map of its own for each job" in done.stderr
    assert "Traceback" not in done.stderr
    with xr.open_dataset(tmp_path / "one.nc") as first:  # the first job's map, intact
        assert "crushing_angle: 120" in first.attrs["config_yaml"]


def test_open_maps_stacks_the_two_models_along_model():
    # the improved law's own options are not settings of the original law: not dims
    stacked = open_maps([str(PAPER / "fig5_original.nc"), str(PAPER / "fig5_improve?.nc")])
    assert stacked.label.dims == ("model", "nu", "omega0")
    for model in ("original", "improved"):
        with xr.open_dataset(PAPER / f"fig5_{model}.nc") as alone:
            np.testing.assert_array_equal(stacked.label.sel(model=model).values, alone.label)


def test_the_keys_a_multirun_sweeps_are_read_by_hydras_parser():
    from drillsweep.cli.sweep import _swept_keys

    argv = ["-m", "grid=quick,wob_rpm", "+axes.model.n_rows=[4],[6]", "model=original,improved",
            "solver.dt=1e-3", "model.crushing_angle=range(120,151,15)",
            "+axes.solver.dt=[1,2]"]  # fmt: skip
    assert _swept_keys(argv) == ["grid", "axes.model.n_rows", "model.crushing_angle"]


def test_open_maps_refuses_maps_that_do_not_differ_or_do_not_exist(tmp_path, serial_map):
    _, spec = serial_map
    copy = tmp_path / "copy.nc"
    shutil.copy(spec.output_path, copy)
    with pytest.raises(ParameterError, match="differ"):
        open_maps([spec.output_path, copy])
    with pytest.raises(ParameterError, match="paths"):
        open_maps(str(tmp_path / "none-*.nc"))
