"""Adaptive refinement (``grid.refine``): which cells it simulates, and the maps it makes."""

import matplotlib
import matplotlib.pyplot
import numpy as np
import pytest
from conftest import FAST, outputs
from matplotlib.collections import PatchCollection

from drillsweep import ParameterError, plot_map
from drillsweep.refine import lattice, refine
from drillsweep.sweep import run, sweep_spec

matplotlib.use("Agg")


def _lookup(truth, calls=None):
    def compute(flat):
        if calls is not None:
            calls.append(flat)
        return truth.ravel()[flat]

    return compute


def test_the_rectangles_whose_corners_differ_are_refined_with_their_neighbours():
    # 17 x 17 cells, two levels: the lattice of every 4th row and column first. Only the
    # corner (0, 16) has another label, so at the first level the rectangle rows 0-4,
    # columns 12-16 is refined, and with it its neighbours (rows 0-8, columns 8-16);
    # at the second, the rectangle rows 0-2, columns 14-16 and its neighbours (rows 0-4,
    # columns 12-16). Nothing else is simulated, and every other cell is inferred 0.
    truth = np.zeros((1, 17, 17), np.int8)
    truth[0, 0, 16] = 1
    labels, simulated = refine(1, (17, 17), 2, _lookup(truth))
    expected = np.zeros((17, 17), bool)
    expected[np.ix_(lattice(17, 4), lattice(17, 4))] = True
    expected[np.ix_(np.arange(0, 9, 2), np.arange(8, 17, 2))] = True
    expected[0:5, 12:17] = True
    np.testing.assert_array_equal(simulated[0], expected)
    np.testing.assert_array_equal(labels, truth)


def test_a_boundary_and_an_island_wider_than_the_coarse_lattice_come_out_exactly():
    rows, cols = 200, 200
    r, c = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    truth = np.zeros((2, rows, cols), np.int8)
    truth[0] = c > 120 + 10 * np.sin(r / 15)  # a wavy boundary
    truth[0][(r - 50) ** 2 + (c - 40) ** 2 < 15**2] = 2  # an island 30 cells across
    truth[1] = np.where(c < 30, (7 * r + 13 * c) % 3, 1)  # a band of mixed labels
    calls = []
    labels, simulated = refine(2, (rows, cols), 3, _lookup(truth, calls))
    np.testing.assert_array_equal(labels, truth)
    assert simulated.mean() < 0.15  # the boundary, the island's rim and the mixed band
    assert simulated[1][:, :30].all()  # the mixed band is simulated whole
    flat = np.concatenate(calls)
    assert np.unique(flat).size == flat.size  # no cell is simulated twice
    # an island narrower than the coarse lattice (32 cells at five levels) can be missed
    labels, _ = refine(2, (rows, cols), 5, _lookup(truth))
    assert (labels[0] != truth[0]).sum() > 0


def test_a_refined_sweep_is_the_full_sweep_where_it_simulates_and_resumes(tmp_path):
    # a strip across the original model's stationary boundary and a second value of an
    # axis: every slice is refined on its own plane
    grid = ("grid.omega0_min=3.0", "grid.omega0_max=7.0", "grid.n_omega0=9",
            "grid.nu_min=0.5", "grid.nu_max=2.0", "grid.n_nu=5",
            "+axes.drillstring.axial_damping_ratio=[0.1,0.2]", "model=original")  # fmt: skip
    full, _, _ = run(_config(tmp_path, "full", *grid))
    refined, summary, _ = run(_config(tmp_path, "refined", *grid, "grid.refine=2"))
    np.testing.assert_array_equal(refined.label.values, full.label.values)
    inferred = refined.inferred.values == 1
    assert refined.inferred.attrs["flag_meanings"] == "simulated inferred"
    assert 0 < inferred.sum() == summary.inferred_points
    assert summary.computed_points + summary.inferred_points == full.label.size
    assert np.isnan(refined.rotation_speed_amplitude.values[inferred]).all()
    assert (refined.status.values[inferred] == -1).all()
    simulated = ~inferred
    np.testing.assert_array_equal(
        refined.rotation_speed_amplitude.values[simulated],
        full.rotation_speed_amplitude.values[simulated],
    )
    # the linear theory's growth rate, refined on its sign: the full map's sign in every
    # cell and its value where it was computed (the coarse lattice: every 4th row and
    # column); the interpolation between is the unit test's below
    rate, exact = refined.linear_growth_rate.values, full.linear_growth_rate.values
    assert "adaptive refinement" in refined.linear_growth_rate.attrs["comment"]
    np.testing.assert_array_equal(rate < 0, exact < 0)
    assert (rate[..., ::4, ::4] == exact[..., ::4, ::4]).all()
    # the figure dots the inferred cells, one patch each, and says so in its legend
    plane = refined.isel(axial_damping_ratio=0)
    ax = plot_map(plane)
    dotted = [
        c for c in ax.collections if isinstance(c, PatchCollection) and c.get_hatch() == "...."
    ]
    assert len(dotted) == 1 and len(dotted[0].get_paths()) == int((plane.inferred == 1).sum())
    assert "label inferred, not simulated" in [t.get_text() for t in ax.get_legend().get_texts()]
    matplotlib.pyplot.close(ax.figure)
    again, summary, _ = run(_config(tmp_path, "refined", *grid, "grid.refine=2"))
    assert summary.computed_points == 0  # every simulated point came from its tiles
    np.testing.assert_array_equal(again.inferred.values, refined.inferred.values)


def test_a_refined_sweep_over_a_full_sweeps_tiles_takes_every_saved_run(tmp_path):
    # the same run directory: the full sweep's tiles hold every point, so the refined
    # sweep computes nothing and infers nothing; with the label check, inferred cells of
    # a fresh refined sweep carry the flag `inferred`, never a claim that they were checked
    from drillsweep.checks import DETERMINED_NAMES, INFERRED

    grid = ("grid.omega0_min=3.0", "grid.omega0_max=7.0", "grid.n_omega0=9",
            "grid.nu_min=0.5", "grid.nu_max=2.0", "grid.n_nu=5", "model=original")  # fmt: skip
    runs = f"output.run_dir={tmp_path}/shared"
    full, _, _ = run(_config(tmp_path, "full", *grid, runs))
    refined, summary, _ = run(_config(tmp_path, "refined", *grid, runs, "grid.refine=2"))
    assert summary.computed_points == 0 and summary.inferred_points == 0
    assert (refined.inferred.values == 0).all()
    np.testing.assert_array_equal(refined.label.values, full.label.values)
    np.testing.assert_array_equal(refined.status.values, full.status.values)
    checked, _, _ = run(_config(tmp_path, "checked", *grid, "grid.refine=2", "check.labels=all"))
    inferred = checked.inferred.values == 1
    assert inferred.any()
    assert (checked.determined.values[inferred] == INFERRED).all()
    assert (checked.determined.values[~inferred] != INFERRED).all()
    assert checked.determined.attrs["flag_meanings"].split()[INFERRED] == "inferred"
    assert DETERMINED_NAMES[INFERRED] == "inferred"


def test_a_plane_of_one_cell_or_one_line_is_refined_too():
    for shape in ((1, 1), (1, 7), (7, 1)):
        truth = np.zeros((2, *shape), np.int8)
        truth[1, -1, -1] = 1
        labels, simulated = refine(2, shape, 2, _lookup(truth))
        np.testing.assert_array_equal(labels, truth)
        assert simulated[:, 0, 0].all() and simulated[:, -1, -1].all()


def _config(tmp_path, name, *overrides):
    from drillsweep.config import compose_config

    return compose_config(*FAST, *outputs(tmp_path, name), *overrides)


def test_refine_levels_are_validated_by_name(composer):
    with pytest.raises(ParameterError, match="grid.refine"):
        sweep_spec(composer(*FAST, "grid.refine=-1"))


def test_refined_values_keep_the_sign_of_a_field_and_interpolate_the_rest():
    # f = x² + y² − 0.4² on [-1, 1]²: its sign changes on a circle. Refinement on the sign
    # must give every point of a 129 × 129 grid its sign, f itself where it computed it,
    # and elsewhere f interpolated bilinearly: within h² (|f_xx| + |f_yy|) / 8 = h² / 2
    # for the coarse lattice's spacing h, the widest rectangle it interpolates in
    from drillsweep.refine import refine_values

    n, levels = 129, 4
    x = np.linspace(-1.0, 1.0, n)
    field = x[:, None] ** 2 + x[None, :] ** 2 - 0.4**2

    def compute(flat):
        return field.ravel()[flat]

    values, computed = refine_values(1, (n, n), levels, compute, lambda v: v < 0.0)
    values, computed = values[0], computed[0]
    assert np.array_equal(values < 0.0, field < 0.0)
    assert np.array_equal(values[computed], field[computed])
    coarse = (x[1] - x[0]) * 2**levels
    assert np.max(np.abs(values - field)) <= 0.5 * coarse**2  # f'' = 2 in x and y
    assert 0.0 < np.abs(values - field)[~computed].max()
    assert computed.mean() < 0.4
