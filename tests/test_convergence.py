"""The convergence report: bands, label changes and agreement on maps made to order."""

import numpy as np
import pytest
import xarray as xr

from drillsweep.convergence import bands, compare
from drillsweep.outputs import LABEL_CODES


def _map(dt, labels, amplitude, rest):
    omega0 = np.array([1.0, 3.0, 5.0, 7.0])
    nu = np.array([0.5, 1.0])
    dims = ("nu", "omega0")
    growth = np.where(omega0 < 6.0, 0.1, -0.1)[None, :].repeat(2, 0)
    variables = {
        "label": (dims, np.asarray(labels, np.int8)),
        "linear_growth_rate": (dims, growth),
        "rotation_speed_amplitude": (dims, np.asarray(amplitude, float)),
        "depth_of_cut_amplitude": (dims, np.ones((2, 4))),
        "stick_fraction": (dims, np.zeros((2, 4))),
        "rest_fraction": (dims, np.asarray(rest, float)),
        "bounce_fraction": (dims, np.zeros((2, 4))),
    }
    return xr.Dataset(variables, coords={"nu": nu, "omega0": omega0}, attrs={"solver_dt": dt})


def test_bands_label_changes_and_agreement_are_counted_per_cell():
    osc, stat = LABEL_CODES["oscillating"], LABEL_CODES["stationary"]
    labels = [[osc, osc, osc, stat], [osc, osc, osc, stat]]
    fine = _map(5e-4, labels, np.ones((2, 4)), np.full((2, 4), 0.3))
    coarse_labels = [[stat, osc, osc, stat], [osc, osc, osc, stat]]  # one stick-band change
    amplitude = [[1.0, 1.02, 1.05, 1.0], [1.0, 1.0, 1.0, 1.0]]  # one cell 5 % off
    rest = [[0.3, 0.3, 0.3, 0.3], [0.3, 0.3, 0.34, 0.3]]  # one cell 0.04 off
    coarse = _map(1e-3, coarse_labels, amplitude, rest)
    # the stick-band cell that changes is flagged undetermined: no determined cell changes
    coarse["determined"] = (("nu", "omega0"), np.array([[0, 1, 1, 1], [1, 1, 1, 1]], np.int8))
    report = compare([coarse, fine], "toy", rel=0.03, fraction_tol=0.03)
    bands = report.bands
    assert bands["omega0 < 2"]["cells"] == 2
    assert bands["omega0 < 2"]["label_change_per_halving"] == [0.5]
    assert bands["omega0 < 2"]["determined_label_change_per_halving"] == [0.0]
    assert bands["omega0 < 2"]["nonstationary_cells"] == 1
    assert bands["linearly unstable"]["cells"] == 4
    assert bands["linearly unstable"]["label_change_per_halving"] == [0.0]
    # of the four unstable cells, (3, 0.5) agrees, (5, 0.5) is 5 % off, (5, 1) 0.04 off
    assert bands["linearly unstable"]["within_tolerance_of_finest"] == [pytest.approx(0.5)]
    assert bands["linearly stable"]["nonstationary_cells"] == 0
    assert bands["linearly stable"]["within_tolerance_of_finest"] == [None]
    assert report.steps == [1e-3, 5e-4]
    assert "linearly unstable" in str(report)


def test_cells_whose_metrics_a_perturbed_kick_moves_are_reported_apart():
    osc = LABEL_CODES["oscillating"]
    labels = np.full((2, 4), osc)
    fine = _map(5e-4, labels, np.ones((2, 4)), np.full((2, 4), 0.3))
    amplitude = [[1.0, 1.05, 1.0, 1.0], [1.0, 1.0, 1.06, 1.0]]  # two cells 5-6 % off
    coarse = _map(1e-3, labels, amplitude, np.full((2, 4), 0.3))
    # the perturbed kick moves one of them (and one good cell) by more than 3 %
    kicked = _map(1e-3, labels, [[1.0, 1.2, 1.0, 1.0], [1.0, 1.0, 1.06, 0.9]], np.full((2, 4), 0.3))
    # a label flag that says otherwise (every label undetermined) must not enter here
    coarse["determined"] = (("nu", "omega0"), np.zeros((2, 4), np.int8))
    report = compare([coarse, fine], "toy", rel=0.03, fraction_tol=0.03, perturbed=kicked)
    overall = report.overall
    assert overall["nonstationary_cells"] == 8
    assert overall["within_tolerance_of_finest"] == [pytest.approx(6 / 8)]
    assert overall["metrics_determined"] == 6
    # of the six determined cells one, (5, 1), is 6 % off
    assert overall["within_tolerance_of_finest_where_determined"] == [pytest.approx(5 / 6)]
    unstable = report.bands["linearly unstable"]
    assert unstable["metrics_determined"] == 3  # (3, 0.5) moved by the kick
    assert sum(band["metrics_determined"] for band in report.bands.values()) == 6
    assert "metrics determined" in str(report)
    assert "metrics_determined" not in compare([coarse, fine], "toy").overall


def test_the_stick_band_is_omega0_below_2_not_the_label_checks_wider_edge():
    # the label check reruns every cell to 10 % beyond the band's edge (checks.CHECKED_BAND);
    # the bands that the convergence report counts in are the stick band itself
    stat = LABEL_CODES["stationary"]
    stability_map = _map(1e-3, np.full((2, 4), stat), np.ones((2, 4)), np.zeros((2, 4)))
    stability_map = stability_map.assign_coords(omega0=[1.9, 2.1, 3.0, 7.0])
    masks = bands(stability_map)
    assert masks["omega0 < 2"][0].tolist() == [True, False, False, False]
    assert masks["linearly unstable"][0].tolist() == [False, True, True, False]
