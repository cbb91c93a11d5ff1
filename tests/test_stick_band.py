"""The stick band's pieces, each against something independent: Student's t table, a
process of known variance, the logistic map's exponent, the kernel's stationary, periodic
and chaotic cells, the statistics stop against the intervals recomputed from the stored
run, the labels and reasons from intervals, and the replicas' binomial shares."""

import dataclasses

import numpy as np
import pytest

from drillsweep import batch_means, lyapunov
from drillsweep.checks import REASON_CODES, statistical_determination
from drillsweep.irregular import (
    IRREGULAR,
    PERIODIC,
    STAGE_FIELDS,
    STAGE_INDEX,
    CellStage,
    StatisticsOptions,
    long_run,
    long_run_options,
    replica_kicks,
    stationary_share,
)
from drillsweep.labels import BIT_BOUNCE, OSCILLATING, STICK_SLIP, STICK_SLIP_AND_BIT_BOUNCE
from drillsweep.numerics.jit import from_python
from drillsweep.numerics.statistics import t_quantile
from drillsweep.outputs import METRIC_INDEX
from drillsweep.parameters import DrillString
from drillsweep.solver import Simulator, SolverOptions, split_options
from drillsweep.sweep import Physics
from drillsweep.validation import ParameterError

CHAOTIC = (0.789, 1.995)  # original law: twins 1e-6 apart part within 24 s
STATIONARY_POINT = (8.0, 0.5)
LIMIT_CYCLE = (4.0, 2.0)  # oscillating, its first run settles


def test_t_quantile_matches_the_table():
    t = from_python(t_quantile)
    # 97.5 % quantiles of Student's t (Abramowitz & Stegun, table 26.10)
    for dof, table, within in (
        (5, 2.571, 0.01),
        (9, 2.262, 0.002),
        (19, 2.093, 5e-4),
        (99, 1.984, 5e-4),
    ):
        assert t(float(dof)) == pytest.approx(table, rel=within)


def test_batch_means_interval_covers_the_mean_of_a_correlated_process():
    """AR(1), x_k = φ x_{k-1} + e_k: mean 0, long-run variance σ²/(1−φ)². Batches 50
    correlation times long: the intervals hold 0 in about 95 % of 400 replications, and
    their mean half-width is t s_lr / √n of the known long-run variance."""
    rng = np.random.default_rng(7)
    phi, n_batches, batch = 0.9, 20, 500
    n = n_batches * batch
    hits, widths = 0, []
    for _ in range(400):
        e = rng.standard_normal(n)
        x = np.empty(n)
        x[0] = e[0] / np.sqrt(1 - phi**2)
        for k in range(1, n):  # the recursion, short enough in Python
            x[k] = phi * x[k - 1] + e[k]
        mean, half = batch_means.interval(x.reshape(n_batches, batch).mean(axis=1))
        hits += abs(mean) <= half
        widths.append(half)
    assert 0.91 <= hits / 400 <= 0.99
    expected = from_python(t_quantile)(n_batches - 1.0) * (1 / (1 - phi)) / np.sqrt(n)
    assert np.mean(widths) == pytest.approx(expected, rel=0.08)


def test_no_interval_from_too_few_batches():
    assert batch_means.interval([0.1, 0.2, 0.3])[1] == np.inf
    assert np.isfinite(batch_means.interval(np.arange(6.0))[1])


def test_exponent_of_the_logistic_map():
    """The logistic map x -> 4x(1-x) has λ = ln 2 per iteration; twins 1e-12 apart, read
    at unit steps, give it within 0.1 on average over 40 starts."""
    rng = np.random.default_rng(3)
    rates = []
    for x0 in rng.uniform(0.1, 0.9, 40):
        a, b = np.empty(60), np.empty(60)
        a[0], b[0] = x0, x0 + 1e-12
        for k in range(1, 60):
            a[k], b[k] = 4 * a[k - 1] * (1 - a[k - 1]), 4 * b[k - 1] * (1 - b[k - 1])
        distance = np.abs(b - a)
        # EVERY states per fit point: repeat each iterate so that the fit reads each one
        rate, _ = lyapunov.exponent(np.repeat(distance, lyapunov.EVERY), 1.0 / lyapunov.EVERY)
        rates.append(rate)
    assert np.mean(rates) == pytest.approx(np.log(2.0), abs=0.1)


def test_exponent_of_a_decay_and_of_a_growth():
    t = np.arange(0, 20, 1e-3)
    assert lyapunov.exponent(1e-10 * np.exp(-0.3 * t), 1e-3)[0] == pytest.approx(-0.3, rel=1e-6)
    rate, span = lyapunov.exponent(1e-10 * np.exp(1.5 * t), 1e-3)
    assert rate == pytest.approx(1.5, rel=1e-6)
    assert span == pytest.approx(np.log(1e7) / 1.5, abs=2e-3)  # stops at the ceiling


@pytest.fixture(scope="module")
def stage():
    law, solver = split_options("original", {})
    options = StatisticsOptions(replicas=2, cap=300.0)
    return CellStage(Physics(DrillString(), law, solver), options)


def test_motion_of_known_cells(stage):
    """A stationary cell and a limit cycle have λ <= 0 (their twins stay together or
    close in), the chaotic cell λ above the irregular threshold."""
    stationary = stage.run(*STATIONARY_POINT, 0, True)
    cycle = stage.run(*LIMIT_CYCLE, OSCILLATING, True)
    chaotic = stage.run(*CHAOTIC, STICK_SLIP_AND_BIT_BOUNCE, True)
    rate = STAGE_INDEX["lyapunov_exponent"]
    assert stationary[rate] < -0.1 and stationary[STAGE_INDEX["motion"]] == PERIODIC
    assert cycle[rate] < 0.02 and cycle[STAGE_INDEX["motion"]] == PERIODIC
    assert (
        chaotic[rate] > 2 * stage.options.irregular_exponent
        and chaotic[STAGE_INDEX["motion"]] == IRREGULAR
    )
    # only an irregular cell has long-run statistics
    assert np.isnan(cycle[STAGE_INDEX["stick_fraction"]])
    assert np.isfinite(chaotic[STAGE_INDEX["stick_fraction_half_step"]])
    # the replicas of the first run: a stationary cell stays stationary, a chaotic one moving
    assert stationary[STAGE_INDEX["stationary_share"]] == 1.0
    assert chaotic[STAGE_INDEX["stationary_share"]] == 0.0
    assert chaotic[STAGE_INDEX["replicas"]] == 3


def _long(solver: SolverOptions, **changes):
    law, _ = split_options("original", {})
    options = dataclasses.replace(long_run_options(solver, StatisticsOptions(cap=600.0)), **changes)
    return Simulator(DrillString(), law, options)


def _stopped_batches(simulator, solver):
    """The batch means of the simulator's last run, recomputed from its stored states."""
    return batch_means.batches(
        simulator.histories(), solver.dt, simulator.batch_blocks * solver.check_steps,
        int(solver.statistics_transient / solver.check_interval) * solver.check_steps, 0.0,
    )  # fmt: skip


def _kernel_rule(per_batch, k, threshold, fraction_tol=0.15, relative_tol=0.3):
    """The statistics stop's rule over the first k batches, recomputed in Python."""
    for name in ("stick_fraction", "rest_fraction", "off_bottom_fraction"):
        mean, half = batch_means.interval(per_batch[name][:k])
        if half > fraction_tol:
            return False
        # the events' intervals clear the label's threshold (rest is no event)
        decided = mean - half > threshold or mean + half < threshold
        if threshold > 0.0 and name != "rest_fraction" and not decided:
            return False
    for name in ("rotation_speed_mean",):
        mean, half = batch_means.interval(per_batch[name][:k])
        if half > relative_tol * abs(mean):
            return False
    return True


def test_statistics_stop_ends_once_the_intervals_are_narrow():
    """With loose tolerances the kernel stops before the cap (code 3), and the intervals
    recomputed from the stored run are within them; with tight ones it runs to the cap."""
    _, solver = split_options("original", {})
    loose = _long(solver, statistics_fraction_tolerance=0.15, statistics_relative_tolerance=0.3)
    result = loose.run(*CHAOTIC)
    assert result.metrics[METRIC_INDEX["early_stop"]] == 3.0
    stopped = result.metrics[METRIC_INDEX["time_end"]]
    assert stopped < 600.0
    stats = long_run(loose, *CHAOTIC)
    for name in batch_means.FRACTIONS:
        assert stats[f"{name}_interval"] <= 0.15
    assert stats["rotation_speed_mean_interval"] <= 0.3 * abs(stats["rotation_speed_mean"])
    assert stats["converged"] == 1.0  # the stop's rule and the map's flag are one
    # the stop is the first batch's end at which the kernel's rule holds: recomputed from
    # the stored run, it holds at n batches and not at n - 1
    per_batch = _stopped_batches(loose, solver)
    n = per_batch["stick_fraction"].size
    assert n == round((stopped - solver.statistics_transient) / solver.statistics_batch)
    threshold = loose.options.statistics_event_threshold
    assert threshold == StatisticsOptions().event_threshold  # decide_labels: on by default
    assert _kernel_rule(per_batch, n, threshold)
    assert n == solver.statistics_min_batches or not _kernel_rule(per_batch, n - 1, threshold)
    tight = _long(solver, statistics_fraction_tolerance=1e-4, duration=200.0)
    assert tight.run(*CHAOTIC).metrics[METRIC_INDEX["time_end"]] == pytest.approx(200.0)


def test_statistics_stop_waits_for_a_decided_label():
    """A threshold inside the stick fraction's interval at the stop of a run that need
    not decide its label: the run with that threshold goes on, to the first batch at
    which the interval clears it (or the cap)."""
    _, solver = split_options("original", {})
    loose = dict(statistics_fraction_tolerance=0.15, statistics_relative_tolerance=0.3)
    free = _long(solver, statistics_event_threshold=0.0, **loose)
    free.run(*CHAOTIC)
    first = _stopped_batches(free, solver)
    n = first["stick_fraction"].size
    threshold = batch_means.interval(first["stick_fraction"])[0]  # the mean: undecided
    assert _kernel_rule(first, n, 0.0) and not _kernel_rule(first, n, threshold)
    waiting = _long(solver, statistics_event_threshold=threshold, **loose)
    result = waiting.run(*CHAOTIC)
    later = _stopped_batches(waiting, solver)
    m = later["stick_fraction"].size
    assert m > n
    if result.metrics[METRIC_INDEX["early_stop"]] == 3.0:
        assert _kernel_rule(later, m, threshold) and not _kernel_rule(later, m - 1, threshold)
    else:
        assert result.metrics[METRIC_INDEX["time_end"]] == pytest.approx(600.0)


def test_statistics_stop_needs_the_check_intervals():
    with pytest.raises(ParameterError, match="solver.statistics_stop"):
        SolverOptions(statistics_stop=True, early_stop=False)
    with pytest.raises(ParameterError, match="solver.statistics_min_batches"):
        SolverOptions(statistics_min_batches=2)
    with pytest.raises(ParameterError, match="solver.statistics_event_threshold"):
        SolverOptions(statistics_event_threshold=-0.1)
    with pytest.raises(ParameterError, match="statistics.decide_labels"):
        StatisticsOptions(decide_labels="yes")


def test_labels_from_intervals():
    from drillsweep.labels import statistical_labels

    stick = (np.array([0.3, 0.001, 0.3, 0.012, 0.0]), np.array([0.05, 0.002, 0.05, 0.01, 0.0]))
    loose = (np.array([0.2, 0.2, 0.0, 0.0, 0.0]), np.array([0.05, 0.05, 0.0, 0.0, 0.0]))
    labels, decided = statistical_labels(stick, loose, 0.01)
    assert list(labels) == [
        STICK_SLIP_AND_BIT_BOUNCE, BIT_BOUNCE, STICK_SLIP, OSCILLATING, OSCILLATING,
    ]  # fmt: skip
    assert list(decided) == [True, True, True, False, True]  # 0.012 ± 0.01 holds 0.01


def _values(**changes):
    base = {name: np.array([np.nan]) for name in STAGE_FIELDS}
    for suffix in ("", "_half_step"):
        for name in batch_means.QUANTITY_NAMES:
            base[f"{name}{suffix}"] = np.array([0.3])
            base[f"{name}_interval{suffix}"] = np.array([0.04])
        base[f"converged{suffix}"] = np.array([1.0])
        base[f"status{suffix}"] = np.array([0.0])
    base["motion"] = np.array([float(IRREGULAR)])
    base.update({k: np.array([v]) for k, v in changes.items()})
    return base


@pytest.mark.parametrize(
    "changes, reason",
    [
        ({}, "none"),
        ({"stick_fraction_half_step": 0.39}, "statistics_move_at_half_step"),
        ({"stick_fraction_half_step": 0.37}, "none"),  # the intervals still overlap
        ({"converged_half_step": 0.0}, "not_converged_at_cap"),
        ({"stick_fraction": 0.02, "stick_fraction_interval": 0.015}, "label_undecided"),
        ({"stick_fraction_half_step": 0.02, "stick_fraction_interval_half_step": 0.015},
         "label_undecided_at_half_step"),  # decided at dt, not at dt/2
        (
            {"off_bottom_fraction_half_step": 0.004,
             "off_bottom_fraction_interval_half_step": 0.001,
             "off_bottom_fraction": 0.06, "off_bottom_fraction_interval": 0.01},
            "label_changes_at_half_step",
        ),
        ({"status": 1.0}, "long_run_failed"),
    ],
)  # fmt: skip
def test_determination_of_irregular_cells(changes, reason):
    codes, reasons, _ = statistical_determination(_values(**changes), 0.01)
    assert reasons[0] == REASON_CODES[reason]
    assert codes[0] == (1 if reason == "none" else 0)


def test_determination_without_convergence():
    codes, reasons, _ = statistical_determination(_values(converged=0.0), 0.01, False)
    assert codes[0] == 1 and reasons[0] == REASON_CODES["none"]


def test_replica_shares_are_binomial():
    share, error = stationary_share([True, False, False, False, True])
    assert share == pytest.approx(0.4)
    assert error == pytest.approx(np.sqrt(0.4 * 0.6 / 5))
    assert stationary_share([True, True])[1] == 0.0
    kicks = replica_kicks(1.1, 4, 0.05)
    assert np.allclose(kicks, 1.1 * (1 + 0.05 * np.array([-1, -0.5, 0.5, 1])))
    assert replica_kicks(1.1, 0, 0.05).size == 0


def test_statistics_options_refuse_bad_values():
    with pytest.raises(ParameterError, match="statistics.cap"):
        StatisticsOptions(cap=-1.0)
    with pytest.raises(ParameterError, match="statistics.replicas"):
        StatisticsOptions(replicas=100)


BAND = (
    "model=original",
    "grid.omega0_min=0.6",
    "grid.omega0_max=2.1",
    "grid.n_omega0=4",
    "grid.nu_min=1.0",
    "grid.nu_max=2.4",
    "grid.n_nu=3",
    "check.labels=all",
    "statistics.enabled=true",
    "statistics.cap=300",
    "statistics.replicas=2",
    "parallel.n_jobs=1",
)


@pytest.fixture(scope="module")
def band_map(tmp_path_factory):
    from drillsweep.config import compose_config
    from drillsweep.sweep import run
    from tests.conftest import outputs

    tmp_path = tmp_path_factory.mktemp("band")
    cfg = compose_config(*BAND, *outputs(tmp_path, "band"))
    stability_map, summary, spec = run(cfg)
    return stability_map, summary, cfg


def test_stage_map_variables(band_map):
    """The map of a sweep with the stage: every new variable has units or flags, the
    irregular cells have their exponent above the threshold and long-run statistics, their
    determined codes are the statistical rule's, and their labels are the statistics'
    wherever those decide them."""
    ds, _, _ = band_map
    motion = ds.motion.values
    assert (motion == IRREGULAR).any()
    for name in ("lyapunov_exponent", "long_run_stick_fraction", "long_run_stick_fraction_interval",
                 "long_run_rotation_speed_p99", "long_run_stick_slip_severity", "stick_batch_share",
                 "stationary_share", "long_run_time_half_step"):  # fmt: skip
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"], name
    irregular = motion == IRREGULAR
    assert (ds.lyapunov_exponent.values[irregular] > 0.1).all()
    assert np.isfinite(ds.long_run_stick_fraction.values[irregular]).all()
    assert np.isnan(ds.long_run_stick_fraction.values[~irregular]).all()
    fields = {
        name: ds[f"long_run_{name}"].values for name in STAGE_FIELDS if f"long_run_{name}" in ds
    }
    fields["motion"] = motion
    fields["converged"] = ds.long_run_converged.values
    fields["converged_half_step"] = ds.long_run_converged_half_step.values
    fields["status"] = np.zeros(motion.shape)
    fields["status_half_step"] = np.zeros(motion.shape)
    codes, reasons, labels = statistical_determination(fields, 0.01)
    assert (ds.determined.values[irregular] == codes[irregular]).all()
    assert (ds.undetermined_reason.values[irregular] == reasons[irregular]).all()
    decided = irregular & (reasons != REASON_CODES["label_undecided"])
    assert (ds.label.values[decided] == labels[decided]).all()


def test_stage_resumes_from_its_tiles(band_map, tmp_path):
    """The same command again computes nothing: the stage's tiles are kept and reused."""
    from drillsweep.sweep import run

    ds, summary, cfg = band_map
    stage = dict(summary.reruns)["stick band"]
    assert stage.computed_points > 0
    again, summary, _ = run(cfg)
    assert dict(summary.reruns)["stick band"].computed_points == 0
    assert (again.lyapunov_exponent.fillna(-9) == ds.lyapunov_exponent.fillna(-9)).all()


def test_relabel_takes_the_decided_statistical_labels():
    from drillsweep.sweep import StageResult

    window = np.array([OSCILLATING, STICK_SLIP, BIT_BOUNCE, OSCILLATING])
    stage = StageResult(
        values=np.empty((4, 0)),
        irregular=np.array([True, True, True, False]),
        labels=np.array([STICK_SLIP, OSCILLATING, STICK_SLIP, STICK_SLIP], np.int8),
        determined=np.zeros(4, np.int8),
        reasons=np.array(
            [REASON_CODES["none"], REASON_CODES["label_undecided"],
             REASON_CODES["not_converged_at_cap"], REASON_CODES["window_rule"]], np.int8,
        ),
        summary=None,
    )  # fmt: skip
    # decided: taken (also where not converged); undecided and not irregular: the window's
    assert list(stage.relabel(window)) == [STICK_SLIP, STICK_SLIP, STICK_SLIP, OSCILLATING]


def test_convergence_of_stage_maps_counts_what_changes(band_map):
    """``convergence.compare_statistics`` on two maps made from the stage map: every cell
    of the band irregular and determined, stick-slip with the same statistics at dt, dt/2
    and dt/4, but for one cell whose label the fine map changes and another whose long run
    at dt/4 (the fine map's second) sticks no more. Exactly those are counted."""
    from drillsweep.convergence import compare_statistics

    ds, _, _ = band_map
    coarse = ds.transpose("nu", "omega0").copy(deep=True)
    band = (coarse.omega0 < 2).broadcast_like(coarse.label).values
    coarse["motion"][:] = np.where(band, IRREGULAR, PERIODIC)
    coarse["determined"][:] = 1
    coarse["label"][:] = np.where(band, STICK_SLIP, OSCILLATING)
    values = {"stick_fraction": (0.3, 0.02), "rest_fraction": (0.5, 0.02),
              "off_bottom_fraction": (0.0, 0.0)}  # fmt: skip
    for name, (mean, half) in values.items():
        for suffix in ("", "_half_step"):
            coarse[f"long_run_{name}{suffix}"][:] = mean
            coarse[f"long_run_{name}_interval{suffix}"][:] = half
    fine = coarse.copy(deep=True)
    (i, j), (k, m) = np.argwhere(band)[:2]
    fine["label"][i, j] = OSCILLATING  # the first halving changes this cell's label
    fine["long_run_stick_fraction_half_step"][k, m] = 0.0  # at dt/4: no stick
    fine["long_run_stick_fraction_interval_half_step"][k, m] = 0.0
    report = compare_statistics(coarse, fine)["omega0 < 2"]
    cells = int(band.sum())
    assert report["determined"] == report["determined_irregular"] == cells
    assert report["determined_changed"] == 1
    assert report["irregular_compared_at_quarter_step"] == cells
    assert report["irregular_changed_at_quarter_step"] == 1
    assert report["fractions_agree_at_quarter_step"] == pytest.approx((cells - 1) / cells)
    off_band = compare_statistics(coarse, fine)["linearly unstable"]
    assert off_band["determined_irregular"] == 0 and off_band["determined_changed"] == 0


@pytest.mark.parametrize("point", [CHAOTIC, LIMIT_CYCLE])
def test_window_severity_is_that_of_the_stored_window(point):
    """The window's percentiles and stick-slip severity (the kernel's window_statistics)
    against numpy's over the stored states of the window: the chaotic cell's full run and
    the limit cycle's settled stop."""
    _, solver = split_options("original", {})
    simulator = Simulator(DrillString(), split_options("original", {})[0], solver)
    metrics = simulator.run(*point).metrics
    n_end = int(metrics[METRIC_INDEX["steps"]])
    window = int(round(metrics[METRIC_INDEX["window_length"]] / solver.dt))
    speed = simulator.histories()["rotation_speed"][n_end - window : n_end + 1]
    p01, p99 = np.percentile(speed, [1.0, 99.0])
    assert metrics[METRIC_INDEX["rotation_speed_p01"]] == pytest.approx(p01, rel=1e-12)
    assert metrics[METRIC_INDEX["rotation_speed_p99"]] == pytest.approx(p99, rel=1e-12)
    severity = (p99 - p01) / (2.0 * speed.mean())
    assert metrics[METRIC_INDEX["stick_slip_severity"]] == pytest.approx(severity, rel=1e-9)
    # a robust amplitude: within the window's extremes
    assert metrics[METRIC_INDEX["rotation_speed_min"]] <= p01 < p99
    assert p99 <= metrics[METRIC_INDEX["rotation_speed_max"]]


def test_plot_map_draws_a_stage_variable(band_map, tmp_path):
    """``plot_map(variable=...)`` draws the share of batches with a stick, its colour bar
    named by the variable's long name and units, and the stick band's figure draws each
    panel so; a name the map does not hold is refused."""
    from drillsweep.plots import STICK_BAND_PANELS, plot_map, plot_stick_band

    ds, _, _ = band_map
    ax = plot_map(ds, variable="stick_batch_share", limits=(0.0, 1.0))
    bar = ax.figure.axes[-1]
    share = ds.stick_batch_share.attrs
    assert bar.get_ylabel() == f"{share['long_name']} [{share['units']}]"
    drawn = ax.collections[0].get_array()
    shown = np.ma.masked_invalid(ds.stick_batch_share.transpose("nu", "omega0").values).ravel()
    assert np.ma.allequal(drawn.ravel(), shown)
    with pytest.raises(ParameterError, match="variable"):
        plot_map(ds, variable="no_such_variable")
    fig = plot_stick_band({"original": ds}, tmp_path / "band")
    assert (tmp_path / "band.png").stat().st_size > 0
    assert len(fig.axes) == 2 * len(STICK_BAND_PANELS)  # a panel and its colour bar each


def test_converged_reads_the_quantities_the_stop_narrows():
    """A cell converges when its fractions and mean speed are within the tolerances,
    however wide its percentiles' intervals (reported, not narrowed); not when one of
    those is wide."""
    intervals = {name: (1.0, 0.01) for name in batch_means.QUANTITY_NAMES}
    intervals["rotation_speed_p99"] = (1.0, 0.5)
    assert batch_means.converged(intervals, 0.05, 0.1)
    for name in batch_means.STOPPING:
        wide = dict(intervals, **{name: (1.0, 0.2)})
        assert not batch_means.converged(wide, 0.05, 0.1), name
