"""The paper's claims that this engine confirms, and the committed reproduction results.

Each claim is recomputed here, so that a regression in the kernel is caught; the
committed tables and maps of ``make paper`` are checked against fresh computations.
"""

import csv
from pathlib import Path

import numpy as np
import pytest

from drillsweep import rightmost_root
from drillsweep.checks import DETERMINED, UNDETERMINED
from drillsweep.numerics import layout
from drillsweep.paper import POINTS, RESULTS, RUN, table3
from drillsweep.solver import Simulator, simulate
from drillsweep.storage import open_map
from drillsweep.sweep import Physics

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def runs():
    return {
        (name, model): simulate(*point, model, every=10, **RUN)
        for name, point in POINTS.items()
        for model in ("original", "improved")
    }


def _speed_amplitude(run):
    return 0.5 * (run.attrs["rotation_speed_max"] - run.attrs["rotation_speed_min"])


def test_parameter_1_drills_stationary_in_both_models(runs):
    # the paper: "point 1 in the stable zone"
    assert runs[("parameter 1", "original")].attrs["label"] == "stationary"
    assert runs[("parameter 1", "improved")].attrs["label"] == "stationary"
    assert rightmost_root(*POINTS["parameter 1"]).real < 0


def test_parameter_3_is_unstable_in_the_original_model(runs):
    # the paper: "point 3 in the unstable zone"
    assert runs[("parameter 3", "original")].attrs["label"] != "stationary"
    assert rightmost_root(*POINTS["parameter 3"]).real > 0


def test_brittleness_raises_the_small_amplitudes_of_parameter_1(runs):
    # the paper: "the fluctuation amplitude ... of the improved model is slightly larger"
    original = _speed_amplitude(runs[("parameter 1", "original")])
    improved = _speed_amplitude(runs[("parameter 1", "improved")])
    assert original < improved < 2 * original


def test_brittleness_lowers_the_rotation_speed_amplitude_of_parameter_3(runs):
    # the paper: the rotation-speed amplitude of parameter 3 is reduced (by 42 %)
    original = _speed_amplitude(runs[("parameter 3", "original")])
    improved = _speed_amplitude(runs[("parameter 3", "improved")])
    assert improved < 0.8 * original


def test_committed_table3_is_what_the_engine_computes(runs):
    committed = list(csv.DictReader((ROOT / RESULTS / "table3.csv").open()))
    fresh = table3(runs)
    assert [row["set"] for row in committed] == [row["set"] for row in fresh]
    # the table's amplitudes at the stable points are what is left of the decayed kick,
    # which a change of rounding in the kernel moves (by 2e-13 rad/s and 1e-17 m when the
    # kernel's pieces came to be inlined by LLVM): each is compared to 1e-12 of itself or
    # to 1e-10 of its natural scale (Ω0 ~ 20 rad/s, d0 ~ 1e-4 m), far below any change of
    # the physics or the method
    scales = (("_rad_s", 1e-9), ("_rad_min", 60e-9), ("_mm", 1e-11), ("_m", 1e-14))
    for old, new in zip(committed, fresh, strict=True):
        for key, value in new.items():
            if isinstance(value, float):
                floor = next((s for suffix, s in scales if key.endswith(suffix)), 0.0)
                assert float(old[key]) == pytest.approx(value, rel=1e-12, abs=floor), key
            else:
                assert old[key] == str(value), key


@pytest.mark.parametrize("model", ["original", "improved"])
def test_committed_fig5_map_is_what_the_engine_computes(model):
    path = ROOT / RESULTS / f"fig5_{model}.nc"
    stability_map = open_map(path)
    spec_yaml = stability_map.attrs["config_yaml"]
    assert "n_omega0: 200" in spec_yaml
    # recompute a spread of the cells whose label the numerics decide (the map's flag,
    # every cell checked by make paper) and compare their labels and steps exactly
    determined = stability_map.determined.transpose("nu", "omega0").values == DETERMINED
    assert stability_map.determined.attrs["comment"].endswith(
        "(check.labels = all; drillsweep/checks.py)"
    )
    rng = np.random.default_rng(5)
    i, j = np.argwhere(determined)[rng.choice(int(determined.sum()), 12, replace=False)].T
    physics = _physics_of(stability_map)
    simulator = Simulator(physics.drillstring, physics.law, physics.solver)
    for a, b in zip(i, j, strict=True):
        w, v = float(stability_map.omega0[b]), float(stability_map.nu[a])
        result = simulator.run(w, v)
        assert result.label == int(stability_map.label[a, b]), (w, v)
        assert result.metrics[layout.M_STEPS] == float(stability_map.steps[a, b])


def _physics_of(stability_map) -> Physics:
    import yaml

    from drillsweep.laws import law_option_names, make_law
    from drillsweep.parameters import DrillString
    from drillsweep.solver import SolverOptions

    config = yaml.safe_load(stability_map.attrs["config_yaml"])
    model = dict(config["model"])
    name = model.pop("name")
    options = {k: v for k, v in model.items() if k in law_option_names(name)}
    return Physics(
        DrillString.from_mapping(config["drillstring"]),
        make_law(name, **options),
        SolverOptions(**config["solver"]),
    )


@pytest.mark.parametrize("model", ["original", "improved"])
def test_the_hole_deepens_in_every_cell_of_the_committed_maps(model):
    # the rate of penetration of the bottom-hole surface formulation: never negative, and
    # the feed itself wherever the drilling is stationary (the bit keeps up with the top)
    from drillsweep import DrillString
    from drillsweep.plane import to_dimensional

    stability_map = open_map(ROOT / RESULTS / f"fig5_{model}.nc")
    assert stability_map.attrs["solver_depth_of_cut"] == "surface"
    omega0, nu = np.meshgrid(stability_map.omega0.values, stability_map.nu.values)
    _, feed = to_dimensional(omega0, nu, DrillString())
    rate = stability_map.penetration_rate.transpose("nu", "omega0").values
    assert np.all(rate >= 0.0)
    stationary = stability_map.label.transpose("nu", "omega0").values == 0
    assert stationary.sum() > 20000
    # (to the perturbation early stop leaves, 2e-5 seen, the tolerance 1e-4 being early
    # stop's own; where a resolved decay labels a run stationary before it has died out,
    # to the deviation that remains: up to 8.8e-3 in the original map, 6.4e-4 in the
    # improved map)
    residual = stability_map.residual_deviation.transpose("nu", "omega0").values
    tolerance = np.maximum(1e-4, residual[stationary])
    assert np.all(np.abs(rate[stationary] / feed[stationary] - 1.0) <= tolerance)


@pytest.mark.slow  # reruns every undetermined cell of the 200 x 200 maps
@pytest.mark.parametrize("model", ["original", "improved"])
def test_undetermined_cells_of_the_committed_maps_keep_their_counts_per_band(model):
    # cells whose label the numerics do not decide are compared by counts, not one by
    # one: recomputed here, each label's count per band must be within 25 % (or 10
    # cells) of the committed map's; on the machine that wrote the maps they are equal
    from drillsweep.convergence import bands

    stability_map = open_map(ROOT / RESULTS / f"fig5_{model}.nc")
    physics = _physics_of(stability_map)
    simulator = Simulator(physics.drillstring, physics.law, physics.solver)
    flags = stability_map.determined.transpose("nu", "omega0").values
    committed = stability_map.label.transpose("nu", "omega0").values
    recomputed = committed.copy()
    for a, b in np.argwhere(flags == UNDETERMINED):
        w, v = float(stability_map.omega0[b]), float(stability_map.nu[a])
        recomputed[a, b] = simulator.run(w, v).label
    for name, mask in bands(stability_map).items():
        cells = mask & (flags == UNDETERMINED)
        for code in np.unique(committed[cells]):
            before = int((committed[cells] == code).sum())
            after = int((recomputed[cells] == code).sum())
            assert abs(after - before) <= max(10, 0.25 * before), (name, code, before, after)
