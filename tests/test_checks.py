"""The determined flag: which labels the numerics decide (drillsweep/checks.py)."""

import numpy as np
import pytest
from conftest import FAST

from drillsweep import ParameterError
from drillsweep.checks import DETERMINED, PRESUMED, UNDETERMINED, candidates, determination
from drillsweep.outputs import METRIC_INDEX, N_METRICS
from drillsweep.storage import load_tiles
from drillsweep.sweep import check_specs, execute, label_points, run, sweep_map, sweep_spec

# a strip across the stick band and the stationary boundary of the original model
GRID = ("grid.omega0_min=0.5", "grid.omega0_max=6.5", "grid.n_omega0=13",
        "grid.nu_min=0.5", "grid.nu_max=2.5", "grid.n_nu=5")  # fmt: skip


def test_determination_compares_every_recheck_with_the_first_run():
    labels = np.array([0, 1, 4, 1, 0])
    half = np.array([0, 1, 1, 1, 9])
    kicked = np.array([0, 4, 4, 1, 9])
    codes = determination(labels, [half, kicked], np.array([0, 1, 2]))
    assert codes.tolist() == [DETERMINED, UNDETERMINED, UNDETERMINED, PRESUMED, PRESUMED]


def _metrics(stick, half_range, rest=0.0):
    metrics = np.zeros((len(stick), N_METRICS))
    metrics[:, METRIC_INDEX["stick_fraction"]] = stick
    metrics[:, METRIC_INDEX["rest_fraction"]] = rest
    metrics[:, METRIC_INDEX["rotation_speed_max"]] = half_range
    metrics[:, METRIC_INDEX["rotation_speed_min"]] = -np.asarray(half_range)
    metrics[:, METRIC_INDEX["depth_of_cut_max"]] = 1.0
    return metrics


def test_a_moving_cell_is_determined_only_where_the_reruns_keep_its_motion():
    # four cells of one label each time: stick-slip whose stick fraction the rerun moves
    # from 0.16 to 0.013 (as at (0.695, 0.839) between 1 ms and 0.5 ms), stick-slip whose
    # amplitude moves by 5 %, stick-slip kept within the tolerances, and a stationary
    # cell, whose tiny deviations are not compared
    labels = np.array([2, 2, 2, 0])
    first = _metrics([0.16, 0.2, 0.2, 0.0], [1.0, 1.0, 1.0, 1e-6])
    rerun = _metrics([0.013, 0.2, 0.21, 0.0], [1.0, 1.05, 1.02, 2e-6])
    checked = np.arange(4)
    codes = determination(labels, [labels], checked, first, [rerun])
    assert codes.tolist() == [UNDETERMINED, UNDETERMINED, DETERMINED, DETERMINED]
    # the labels alone would call every cell determined
    assert determination(labels, [labels], checked).tolist() == [DETERMINED] * 4
    # the rest fraction counts as well: kept, the third cell is determined; moved, not
    kept = _metrics([0.16, 0.2, 0.2, 0.0], [1.0, 1.0, 1.0, 1e-6], rest=0.02)
    moved = _metrics([0.16, 0.2, 0.2, 0.0], [1.0, 1.0, 1.0, 1e-6], rest=0.1)
    codes = determination(labels, [labels], checked, first, [kept])
    assert codes.tolist() == [DETERMINED] * 4
    codes = determination(labels, [labels], checked, first, [moved])
    assert codes.tolist() == [UNDETERMINED, UNDETERMINED, UNDETERMINED, DETERMINED]
    # a run that fails in every rerun has no metrics (NaN) to keep: its label decides
    failed = np.array([5])
    nan = np.full((1, N_METRICS), np.nan)
    assert determination(failed, [failed, failed], np.arange(1), nan, [nan, nan]).tolist() == [
        DETERMINED
    ]


def test_candidates_are_the_cells_near_a_threshold_or_another_label():
    shape = (1, 5)
    labels = np.array([0, 0, 0, 1, 1])
    metrics = np.zeros((5, N_METRICS))
    metrics[:, METRIC_INDEX["stationary_depth_of_cut"]] = 1.0
    metrics[:, METRIC_INDEX["depth_of_cut_min"]] = 1.0
    metrics[:, METRIC_INDEX["rotation_speed_min"]] = 10.0
    metrics[:, METRIC_INDEX["deviation_second_half"]] = [1e-6, 5e-4, 1e-6, 0.8, 0.8]
    # cell 1 lies near the tolerance, cells 2 and 3 on the boundary; 0 and 4 far from all
    assert candidates(labels, metrics, shape, np.full(5, 10.0), 1e-3).tolist() == [1, 2, 3]
    metrics[4, METRIC_INDEX["depth_of_cut_min"]] = 0.25  # the depth of an oscillating cycle
    assert 4 not in candidates(labels, metrics, shape, np.full(5, 10.0), 1e-3)
    metrics[4, METRIC_INDEX["depth_of_cut_min"]] = 0.15  # within 20 % of losing contact
    assert 4 in candidates(labels, metrics, shape, np.full(5, 10.0), 1e-3)
    metrics[0, METRIC_INDEX["deviation_second_half"]] = 0.2  # near the decay ceiling, 5 %
    assert 0 in candidates(labels, metrics, shape, np.full(5, 10.0), 1e-3)
    # cell 4 far from every margin again: in the stick band (ω0 < 2), or within 10 % of
    # its edge, it is checked anyway, and not beyond
    metrics[4, METRIC_INDEX["depth_of_cut_min"]] = 1.0
    omega0 = np.array([6.0, 6.0, 6.0, 6.0, 1.5])
    for edge, checked in ((1.5, True), (2.1, True), (2.3, False)):
        omega0[4] = edge
        found = candidates(labels, metrics, shape, np.full(5, 10.0), 1e-3, omega0=omega0)
        assert (4 in found) == checked, edge


def test_the_cells_the_check_skips_are_determined_in_the_full_check(tmp_path):
    common = ("model=original", *GRID, f"output.run_dir={tmp_path}/runs")
    full = sweep_map(*common, "check.labels=all", f"output.path={tmp_path}/all.nc")
    quick = sweep_map(*common, f"output.path={tmp_path}/candidates.nc")
    assert full.determined.attrs["flag_meanings"].split()[UNDETERMINED] == "undetermined"
    codes_full, codes_quick = full.determined.values, quick.determined.values
    assert (codes_full == UNDETERMINED).sum() > 0  # the stick band has undecided cells
    presumed = codes_quick == PRESUMED
    assert presumed.sum() > 10  # the check skips a part of the grid ...
    assert np.all(codes_full[presumed] == DETERMINED)  # ... that the full check decides
    checked = ~presumed
    assert np.array_equal(codes_full[checked], codes_quick[checked])
    np.testing.assert_array_equal(full.label.values, quick.label.values)


def test_the_half_step_rerun_takes_only_the_cells_the_kicked_rerun_leaves_determined(
    tmp_path, composer
):
    common = ("model=original", *GRID, "parallel.progress=false", "check.labels=all",
              f"output.run_dir={tmp_path}/runs", f"output.path={tmp_path}/all.nc")  # fmt: skip
    checked_map, summary, spec = run(composer(*common))
    codes = checked_map.determined.values.ravel()
    half_step, kicked = check_specs(spec)

    def tiles(of):
        return load_tiles(of.run_dir, of.fingerprint, of.n_points, N_METRICS)

    def codes_of(reruns):
        first = tiles(spec)
        metrics = [saved.metrics for _, saved in reruns]
        labels = [label_points(of, saved) for of, saved in reruns]
        every = np.arange(spec.n_points)
        return determination(label_points(spec, first), labels, every, first.metrics, metrics)

    kick = tiles(kicked)
    assert kick.done.all()
    by_kick = codes_of([(kicked, kick)])
    assert (by_kick == UNDETERMINED).sum() > 0  # cells the half step is spared ...
    np.testing.assert_array_equal(tiles(half_step).done, by_kick == DETERMINED)
    # ... whose reruns at dt/2, run now, change no code: the map's are those of both
    # reruns of every cell
    every_half, _ = execute(half_step)
    both = codes_of([(half_step, every_half), (kicked, kick)])
    np.testing.assert_array_equal(codes, both)

    # the summary reports each phase's points and steps, as its tiles hold them
    steps = METRIC_INDEX["steps"]
    assert summary.computed_steps == checked_map.steps.values.sum()
    assert [name for name, _ in summary.reruns] == ["kick changed", "dt/2"]
    (_, by_kicked), (_, by_half) = summary.reruns
    assert by_kicked.computed_points == spec.n_points
    assert by_kicked.computed_steps == kick.metrics[:, steps].sum()
    assert by_half.computed_points == (by_kick == DETERMINED).sum()
    halved = by_kick == DETERMINED
    assert by_half.computed_steps == every_half.metrics[halved, steps].sum()
    assert f"label check, dt/2: {by_half.computed_points} points computed" in str(summary)
    assert 0.0 < summary.kernel_share <= 1.0


def test_a_grid_with_no_candidate_runs_no_recheck(tmp_path):
    # stationary cells far from every threshold and from another label: all presumed,
    # and neither rerun starts (no folder of its own beside the first runs')
    grid = ("grid.omega0_min=8", "grid.omega0_max=11", "grid.n_omega0=3",
            "grid.nu_min=0.4", "grid.nu_max=0.8", "grid.n_nu=2")  # fmt: skip
    paths = (f"output.run_dir={tmp_path}/runs", f"output.path={tmp_path}/m.nc")
    checked = sweep_map("model=original", *grid, "parallel.progress=false", *paths)
    assert (checked.label.values == 0).all()
    assert (checked.determined.values == PRESUMED).all()
    folders = [p.name for p in (tmp_path / "runs").iterdir()]
    assert folders == ["original-" + checked.attrs["fingerprint"][:12]]


def test_check_settings_are_validated_by_name(composer):
    with pytest.raises(ParameterError, match="check.labels"):
        sweep_spec(composer(*FAST, "check.labels=some"))
    with pytest.raises(ParameterError, match="check.kick_perturbation"):
        sweep_spec(composer(*FAST, "check.kick_perturbation=0.5"))
    with pytest.raises(ParameterError, match="check.amplitude_tolerance"):
        sweep_spec(composer(*FAST, "check.amplitude_tolerance=-0.1"))
    with pytest.raises(ParameterError, match="check.fraction_tolerance"):
        sweep_spec(composer(*FAST, "check.fraction_tolerance=2"))
