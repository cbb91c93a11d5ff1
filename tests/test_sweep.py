"""The sweep engine: configuration, scheduling, determinism, resume, and the map it writes."""

import subprocess
import sys

import numpy as np
import pytest
import xarray as xr
from conftest import FAST
from conftest import outputs as _outputs
from hydra.errors import ConfigCompositionException

from drillsweep import LABEL_NAMES, ParameterError
from drillsweep.config import CONFIG_DIR, GROUPS
from drillsweep.labels import LABEL_CODES
from drillsweep.maps import stationary_boundary
from drillsweep.sweep import plan_tiles, run, sweep_spec


def test_every_config_option_composes_and_instantiates(composer):
    for group in [*GROUPS, "model"]:
        options = sorted(p.stem for p in (CONFIG_DIR / group).glob("*.yaml"))
        assert options, group
        for option in options:
            spec = sweep_spec(composer(f"{group}={option}"))
            assert spec.n_points > 0
            if group == "model":
                assert spec.physics.law.name == option


def test_every_experiment_preset_composes_with_both_models(composer):
    presets = sorted(p.stem for p in (CONFIG_DIR / "experiment").glob("*.yaml"))
    assert presets
    for preset in presets:
        for model in ("original", "improved"):
            spec = sweep_spec(composer(f"+experiment={preset}", f"model={model}"))
            assert spec.shape == (200, 200)  # the paper's Fig. 5 grid
            assert spec.output_path.name.startswith(f"fig5_{model}")


def test_overrides_reach_the_run(composer):
    spec = sweep_spec(
        composer(
            "grid.n_omega0=7",
            "grid.nu_max=1.5",
            "model=original",
            "solver.dt=5e-4",
            "solver.depth_of_cut=surface",
            "parallel.n_jobs=1",
            "parallel.tile_size=5",
            "drillstring.n_blades=3",
        )
    )
    assert spec.omega0.size == 7 and spec.nu.max() == 1.5
    assert spec.physics.law.model == "original"
    assert spec.physics.solver.dt == 5e-4 and spec.physics.solver.depth_of_cut == "surface"
    assert spec.n_jobs == 1 and spec.tile_size == 5
    assert spec.physics.drillstring.n_blades == 3


def test_default_grid_covers_table2_and_the_experiment_with_margin(composer):
    spec = sweep_spec(composer())
    assert spec.omega0.min() <= 1 and spec.omega0.max() >= 12
    assert spec.nu.min() <= 0.05 and spec.nu.max() >= 2.5
    fig5 = sweep_spec(composer("grid=fig5"))
    assert fig5.shape == (200, 200)


def test_run_directory_follows_the_numerics_code_and_stays_put_during_a_run(composer, monkeypatch):
    from drillsweep.sweep import physics

    spec = sweep_spec(composer())
    before = spec.run_dir
    # the code changes while the sweep runs (an edit, a checkout): its directory stays
    monkeypatch.setattr(physics, "NUMERICS_DIGEST", "edited")
    assert spec.run_dir == before
    # a sweep started on the new code gets a directory of its own
    assert sweep_spec(composer()).run_dir != before


@pytest.mark.parametrize(
    ("override", "field"),
    [
        ("grid.n_omega0=-3", "grid.n_omega0"),
        ("grid.n_nu=0", "grid.n_nu"),
        ("grid.omega0_min=12", "grid.omega0_max"),  # min above max (max is 11)
        ("grid.nu_min=-0.5", "grid.nu_min"),
        ("parallel.n_jobs=0", "parallel.n_jobs"),
        ("parallel.tile_size=0", "parallel.tile_size"),
        ("parallel.backend=mpi", "parallel.backend"),
        ("solver.dt=0.01", "solver.dt"),  # too coarse for the shortest delay of the grid
        ("solver.window=100", "solver.window"),
        ("model.crushing_angle=190", "model.crushing_angle"),
        ("drillstring.bha_mass=-2", "drillstring.bha_mass"),
    ],
)
def test_invalid_overrides_fail_before_any_simulation(composer, override, field):
    cfg = composer("grid=quick", "grid.omega0_max=11", override)
    with pytest.raises(ParameterError, match=field.replace(".", r"\.")):
        sweep_spec(cfg)


def test_unknown_group_option_and_misspelt_key_fail_at_composition(composer):
    with pytest.raises(ConfigCompositionException, match="model"):
        composer("model=brittle")
    with pytest.raises(ConfigCompositionException, match="grid.n_omega"):
        composer("grid.n_omega=10")


def test_cli_reports_an_invalid_override_and_starts_nothing(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "drillsweep", "grid.n_nu=-3", *_outputs(tmp_path, "bad")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert result.returncode == 2
    assert "grid.n_nu" in result.stderr and "allowed" in result.stderr
    assert not (tmp_path / "runs-bad").exists()


def test_tiles_cover_every_point_once_and_interleave_the_plane():
    todo = np.arange(103)
    tiles = plan_tiles(todo, tile_size=10, n_jobs=2)
    assert sorted(np.concatenate(tiles).tolist()) == todo.tolist()
    assert max(t.size for t in tiles) <= 10
    assert len(plan_tiles(np.arange(30), tile_size=100, n_jobs=2)) == 8  # >= 4 per worker


@pytest.mark.parametrize(
    "overrides",
    [
        ["parallel.n_jobs=2", "parallel.tile_size=4"],
        ["parallel.n_jobs=2", "parallel.tile_size=7"],
        ["parallel=dask", "parallel.n_jobs=2", "parallel.tile_size=6"],
    ],
)
def test_workers_backends_and_tile_sizes_give_equal_maps(serial_map, composer, tmp_path, overrides):
    reference, _ = serial_map
    cfg = composer(*FAST, "model=original", *overrides, *_outputs(tmp_path, "p"))
    stability_map, summary, _ = run(cfg)
    assert summary.computed_points == reference.label.size
    xr.testing.assert_equal(stability_map, reference)


def test_interrupted_sweep_resumes_without_recomputing_finished_tiles(
    serial_map, composer, tmp_path
):
    reference, _ = serial_map
    cfg = composer(
        *FAST,
        "model=original",
        "parallel.n_jobs=1",
        "parallel.tile_size=4",
        *_outputs(tmp_path, "r"),
    )

    class Interrupt(Exception):
        pass

    def stop_after_three(done):
        if done == 3:
            raise Interrupt

    with pytest.raises(Interrupt):
        run(cfg, on_tile=stop_after_three)
    assert not (tmp_path / "r.nc").exists()  # no map, and no partial file
    assert not list(tmp_path.glob("*.tmp")) and not list(tmp_path.glob(".*.tmp"))
    saved_tiles = list((tmp_path / "runs-r").glob("*/tile-*.npz"))
    assert len(saved_tiles) == 3
    done = sum(np.load(p)["indices"].size for p in saved_tiles)

    stability_map, summary, _ = run(cfg)
    assert summary.reused_points == done
    assert summary.computed_points == reference.label.size - done
    xr.testing.assert_equal(stability_map, reference)
    # its steps are those of the points it computed, not of the points it reused
    reused = np.concatenate([np.load(p)["indices"] for p in saved_tiles])
    steps = stability_map.steps.values.ravel()
    assert summary.computed_steps == steps.sum() - steps[reused].sum() > 0
    # a third run computes nothing at all
    _, summary, _ = run(cfg)
    assert summary.computed_points == 0
    assert summary.computed_steps == 0


def test_netcdf_opens_in_plain_xarray_with_flag_meanings(serial_map):
    _, spec = serial_map
    with xr.open_dataset(spec.output_path) as ds:
        label = ds["label"]
        assert label.dtype == np.int8
        assert label.attrs["flag_meanings"].split() == list(LABEL_NAMES)
        np.testing.assert_array_equal(label.attrs["flag_values"], np.arange(len(LABEL_NAMES)))
        for name in ("omega0", "nu", "rotation_speed", "feed_velocity"):
            assert "units" in ds[name].attrs and "long_name" in ds[name].attrs
        for name, variable in ds.data_vars.items():
            assert "long_name" in variable.attrs, name
        assert ds["rotation_speed"].attrs["units"] == "rad/s"
        assert ds.attrs["model"] == "original" and "grid" in ds.attrs["config_yaml"]
        assert "linear_growth_rate" in ds
        import matplotlib

        matplotlib.use("Agg")
        label.plot()


def test_plot_map_draws_one_legend_entry_per_label(serial_map):
    from drillsweep.plots import plot_map

    stability_map, _ = serial_map
    ax = plot_map(stability_map)
    names = [t.get_text() for t in ax.get_legend().get_texts()]
    present = {LABEL_NAMES[c].replace("_", " ") for c in np.unique(stability_map.label)}
    assert set(names) == present | {"stationary boundary"}


def test_stationary_boundary_separates_stationary_cells(serial_map):
    stability_map, _ = serial_map
    stationary = (stability_map.label == LABEL_CODES["stationary"]).values
    assert stationary.any() and not stationary.all()
    omega0, nu = stability_map.omega0.values, stability_map.nu.values
    curves = stationary_boundary(stability_map)
    assert curves
    for curve in curves:
        for w, v in curve:
            # the four cells around a boundary point hold both kinds
            j = np.clip(np.searchsorted(omega0, w) - 1, 0, omega0.size - 2)
            i = np.clip(np.searchsorted(nu, v) - 1, 0, nu.size - 2)
            block = stationary[i : i + 2, j : j + 2]
            assert block.any() and not block.all()


def test_simulated_stationary_region_matches_the_linear_theory_off_the_boundary(composer, tmp_path):
    cfg = composer(
        "model=original",
        "grid.omega0_min=3",
        "grid.omega0_max=8",
        "grid.n_omega0=11",
        "grid.nu_min=0.2",
        "grid.nu_max=2.2",
        "grid.n_nu=3",
        "parallel.progress=false",
        *_outputs(tmp_path, "lin"),
    )
    stability_map, _, _ = run(cfg)
    stationary = (stability_map.label == LABEL_CODES["stationary"]).values
    linear = stability_map.linear_growth_rate.values
    assert stationary.any() and not stationary.all()
    disagree = np.argwhere(stationary != (linear < 0))
    for i, j in disagree:
        neighbours = linear[i, max(j - 1, 0) : j + 2]
        assert (neighbours < 0).any() and (neighbours > 0).any()  # next to the boundary
