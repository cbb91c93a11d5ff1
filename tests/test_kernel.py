"""The solver kernel against independent references.

References: the exact stationary solution; the convergence order of the linear
acceleration method; a second integrator (RK4) and a second depth-of-cut formulation
(bottom-hole surface); the growth rate of the linear theory (``rightmost_root``); the
S ≡ 1 invariant of the improved law; the set-valued friction laws read off the
time series; and cases whose label is known without the classifier.
"""

import math

import numpy as np
import pytest
from conftest import speed_error

from drillsweep import DrillString, ParameterError, rightmost_root, simulate, simulate_point
from drillsweep.laws import ImprovedLaw
from drillsweep.laws.base import eq2_cutting, wear_flats
from drillsweep.numerics import layout
from drillsweep.solver import SolverOptions

STABLE = (7.336, 0.6416)  # Table 2, parameter 1
UNSTABLE = (2.934, 1.099)  # Table 2, parameter 3


def _run(point, model="original", **options):
    defaults = {"duration": 4.0, "window": 1.0, "early_stop": False}
    return simulate(*point, model, **{**defaults, **options})


def _stationary_depth(run):
    return 2 * math.pi * run.attrs["feed_velocity_top"] / run.attrs["rotation_speed_top"]


@pytest.mark.parametrize("point", [STABLE, UNSTABLE])
@pytest.mark.parametrize("depth_of_cut", ["delay", "surface"])
@pytest.mark.parametrize(
    "integrator", ["linear_acceleration", pytest.param("rk4", marks=pytest.mark.slow)]
)
def test_unperturbed_drilling_stays_stationary_to_round_off(point, depth_of_cut, integrator):
    run = _run(point, kick=1.0, duration=2.0, depth_of_cut=depth_of_cut, integrator=integrator)
    speed = run.attrs["rotation_speed_top"]
    d0 = _stationary_depth(run)
    delay = 2 * math.pi / (4 * speed)
    assert run.attrs["time_end"] / delay > 10  # many delays
    assert np.max(np.abs(run.rotation_speed.values - speed)) < 1e-9 * speed
    assert np.max(np.abs(run.depth_of_cut.values - d0)) < 1e-9 * d0
    assert np.max(np.abs(run.axial_velocity.values / run.attrs["feed_velocity_top"] - 1)) < 1e-9
    if depth_of_cut == "delay":
        assert run.attrs["max_delay"] == pytest.approx(delay, rel=1e-9)


@pytest.fixture(scope="module")
def smooth_reference():
    ref_dt = 2.5e-5
    return _run(STABLE, dt=ref_dt, integrator="rk4"), ref_dt


@pytest.mark.slow  # its reference is an RK4 kernel
@pytest.mark.parametrize("depth_of_cut", ["delay", "surface"])
def test_linear_acceleration_method_is_second_order(smooth_reference, depth_of_cut):
    reference, ref_dt = smooth_reference
    steps = np.array([4e-3, 2e-3, 1e-3, 5e-4])
    errors = [
        speed_error(_run(STABLE, dt=dt, depth_of_cut=depth_of_cut), reference, ref_dt)
        for dt in steps
    ]
    order = np.polyfit(np.log(steps), np.log(errors), 1)[0]
    assert order == pytest.approx(2.0, abs=0.05)


@pytest.mark.slow  # an RK4 kernel
def test_the_two_integrators_agree(smooth_reference):
    reference, ref_dt = smooth_reference  # RK4
    kick_size = 0.1 * reference.attrs["rotation_speed_top"]
    la = _run(STABLE, dt=2.5e-4)
    assert speed_error(la, reference, ref_dt) < 1e-6 * kick_size


@pytest.mark.parametrize(
    ("point", "bound"),
    [
        (STABLE, 5e-8),  # t_n0 / dt = 15.0004
        ((7.0996, 0.6416), 3e-7),  # t_n0 / dt = 15.5, a stable point beside it
    ],
)
@pytest.mark.slow  # an RK4 kernel
def test_rk4_step_of_a_fifteenth_of_the_delay_on_a_smooth_run(point, bound):
    # the step benchmarks/peer_jitcdde.py times against JiTCDDE (5 ms), delay formulation,
    # against the other method at 1/8 ms, whose own error is 2e-8 of the kick. Measured
    # over these 4 s: 1.9e-8 and 1.2e-7; the same RK4 step in the surface formulation,
    # second order (the chord between stored steps), is 7.1e-7 and 8.0e-7 off, and fails
    # both bounds
    fine = _run(point, dt=1.25e-4, depth_of_cut="delay")
    rk4 = _run(point, dt=5e-3, depth_of_cut="delay", integrator="rk4")
    kick_size = 0.1 * fine.attrs["rotation_speed_top"]
    assert speed_error(rk4, fine, 1.25e-4) < bound * kick_size


def test_the_two_depth_formulations_agree_on_smooth_runs():
    # compared after the first few delays: the kick at t = 0 leaves a kink in U(Φ) that
    # the surface's nodes resolve to first order only while the blades pass over it
    differences = []
    for dt in (1e-3, 5e-4, 2.5e-4):
        delay = _run(STABLE, dt=dt, depth_of_cut="delay").sel(time=slice(0.5, None))
        surface = _run(STABLE, dt=dt, depth_of_cut="surface").sel(time=slice(0.5, None))
        differences.append(
            np.max(np.abs(delay.depth_of_cut.values - surface.depth_of_cut.values))
            / _stationary_depth(delay)
        )
    assert differences[-1] < 1e-7
    order = np.polyfit(np.log([1e-3, 5e-4, 2.5e-4]), np.log(differences), 1)[0]
    assert order > 1.8  # they converge to one another at the order of the schemes


@pytest.mark.parametrize(
    ("point", "variable", "kick", "start", "end"),
    [
        ((7.336, 0.6416), "rotation_speed", 1.0001, 10.0, 40.0),
        ((6.0, 1.0), "rotation_speed", 1.0001, 10.0, 40.0),
        ((12.0, 2.0), "rotation_speed", 1.0001, 10.0, 40.0),
        ((2.934, 1.099), "depth_of_cut", 1 + 1e-9, 1.0, 4.0),
        ((4.5, 1.0), "depth_of_cut", 1 + 1e-9, 1.0, 4.0),
        ((5.0, 2.0), "depth_of_cut", 1 + 1e-9, 1.0, 4.0),
    ],
)
def test_simulated_growth_rate_matches_the_linear_theory(point, variable, kick, start, end):
    run = _run(point, dt=5e-4, duration=end, kick=kick)
    steady = {
        "rotation_speed": run.attrs["rotation_speed_top"],
        "depth_of_cut": _stationary_depth(run),
    }[variable]
    t = run.time.values
    amplitude = np.abs(run[variable].values - steady)
    inside = np.flatnonzero((t >= start) & (t <= end))[1:-1]
    peaks = [
        k for k in inside if amplitude[k] >= amplitude[k - 1] and amplitude[k] >= amplitude[k + 1]
    ]
    measured = np.polyfit(t[peaks], np.log(amplitude[peaks]), 1)[0]
    predicted = rightmost_root(*point).real
    assert measured == pytest.approx(predicted, rel=0.02)
    assert run.attrs["stick_fraction"] == 0 and run.attrs["loose_fraction"] == 0  # linear regime


def test_improved_law_converges_as_the_step_is_halved():
    steps = np.array([2e-3, 1e-3, 5e-4, 2.5e-4])
    ref_dt = 1.25e-4
    reference = _run(STABLE, "improved", dt=ref_dt)
    errors = np.array(
        [speed_error(_run(STABLE, "improved", dt=dt), reference, ref_dt) for dt in steps]
    )
    assert np.all(np.diff(errors) < 0)
    # from its own equilibrium the kicked run's error is a few 1e-6 rad/s, and part of it
    # is the sawtooth's ripple at the chip rate (kHz), which no step here resolves and
    # each step samples differently: the order measured is 0.6 (0.8 when the run started
    # from eq. 2's state, whose larger transient the step resolves at first order)
    order = np.polyfit(np.log(steps), np.log(errors), 1)[0]
    assert order > 0.5
    assert errors[-1] < 1e-5 * reference.attrs["rotation_speed_top"]


@pytest.mark.slow  # the unity sawtooth's kernels, of both formulations
@pytest.mark.parametrize("point", [STABLE, UNSTABLE])
@pytest.mark.parametrize("depth_of_cut", ["delay", "surface"])
def test_improved_law_with_unit_sawtooth_is_the_original_law(point, depth_of_cut):
    original = _run(point, "original", depth_of_cut=depth_of_cut)
    unity = _run(point, "improved", sawtooth="unity", n_rows=7, depth_of_cut=depth_of_cut)
    # the rows' factors equal one to a few ulp, not exactly, and the unstable point grows
    # that difference to ~3e-12 of each variable's range over the 4 s; a wrong row
    # integral or phase gives differences of order one
    for name in ("rotation_speed", "depth_of_cut", "axial_velocity", "weight_on_bit"):
        scale = np.max(np.abs(original[name].values))
        np.testing.assert_allclose(unity[name].values, original[name].values, atol=1e-9 * scale)


def test_sawtooth_halves_the_mean_cutting_force_unless_its_peak_is_two():
    # the top is feed-controlled, so the mean depth of cut is 2π V0/Ω0 whatever the law;
    # the sawtooth (mean 1/2) shows in the mean bit-rock force instead
    ds = DrillString()

    def mean_weight(model, **options):
        run = _run(STABLE, model, duration=30.0, window=10.0, **options)
        return run, float(run.weight_on_bit.sel(time=slice(20.0, None)).mean())

    original, w_original = mean_weight("original")
    improved, w_improved = mean_weight("improved")
    _, w_peak2 = mean_weight("improved", sawtooth_peak=2.0)
    cutting = w_original - wear_flats(ds).weight
    assert improved.attrs["label"] == "stationary"
    assert improved.attrs["depth_of_cut_mean"] == pytest.approx(
        _stationary_depth(original), rel=1e-3
    )
    assert w_improved - wear_flats(ds).weight == pytest.approx(cutting / 2, rel=1e-3)
    assert w_peak2 == pytest.approx(w_original, rel=1e-4)


# ---- the set-valued friction laws, read off the time series ---------------------------


def test_torsional_stick_holds_within_the_resisting_torque():
    ds = DrillString()
    run = simulate(1.0, 2.0, duration=60.0, window=20.0, early_stop=False)
    stuck = run.stuck.values
    assert stuck.sum() > 1000  # long stick phases
    assert np.all(run.rotation_speed.values[stuck] == 0.0)
    # on a stuck bit the drive torque is the bit-rock torque (Φ̈ = Φ̇ = 0) and stays
    # within what cutting and friction can resist
    capacity = eq2_cutting(ds).torque * run.depth_of_cut.values + wear_flats(ds).torque
    held = stuck[1:] & stuck[:-1]
    torque = run.torque_on_bit.values[1:]
    assert np.all(torque[held] <= capacity[1:][held] * (1 + 1e-9))
    assert np.all(torque[held] >= -wear_flats(ds).torque * (1 + 1e-9))
    # and no axial penetration while stuck
    assert np.all(run.axial_velocity.values[stuck] <= 0.0)
    assert run.attrs["label"] in ("stick_slip", "stick_slip_and_bit_bounce")


def test_axial_rest_on_the_wear_flats_takes_a_reaction_within_zero_to_wf():
    ds = DrillString()
    run = simulate(1.0, 1.0, duration=30.0, window=10.0, early_stop=False)
    resting = run.resting.values & ~run.stuck.values
    assert resting.sum() > 1000
    assert np.all(run.axial_velocity.values[resting] == 0.0)
    held = resting[1:] & resting[:-1]
    cutting = eq2_cutting(ds).weight * run.depth_of_cut.values[1:]
    reaction = run.weight_on_bit.values[1:] - cutting
    tol = 1e-6 * wear_flats(ds).weight
    assert np.all(reaction[held] >= -tol)
    assert np.all(reaction[held] <= wear_flats(ds).weight + tol)


# ---- labels of runs whose outcome is known independently ---------------------------------


def test_label_of_a_linearly_stable_point_is_stationary():
    label, metrics = simulate_point(*STABLE)
    assert rightmost_root(*STABLE).real < 0
    assert label == "stationary"
    assert metrics["early_stop"] == 1.0


def test_label_of_a_linearly_unstable_point_is_not_stationary():
    label, metrics = simulate_point(*UNSTABLE)
    assert rightmost_root(*UNSTABLE).real > 0
    assert label != "stationary"
    assert metrics["deviation_second_half"] > 0.1


def test_forced_lift_off_is_bit_bounce():
    # the bit is pulled up at 50 V0: within one blade period it rises far more than the
    # per-blade depth V0 t_n, so d = n (U(t) - U(t - t_n)) must turn negative
    run = simulate(6.0, 1.0, axial_kick=-50.0, duration=3.0, window=2.9, early_stop=False)
    assert run.attrs["label"] == "bit_bounce"
    assert run.off_bottom.values.any()
    assert run.attrs["loose_fraction"] > 0


def test_forced_stick_is_stick_slip():
    # a large kick makes the bit swing backward; when it comes to rest the drive torque
    # lies within the resisting torque, so it must stick (Φ̇ == 0 on consecutive steps).
    # That needs a torque capacity above the drive at the reversal. With eq. 6 on the
    # bit's own history (delay) the depth of cut there is large; on the bottom-hole
    # surface it is the thin cut of the spin, which cannot hold the drive: the bit
    # turns on, and sticks nowhere
    runs = {
        depth_of_cut: simulate(
            6.0,
            1.0,
            kick=5.0,
            duration=6.0,
            window=5.9,
            early_stop=False,
            depth_of_cut=depth_of_cut,
        )  # fmt: skip
        for depth_of_cut in ("delay", "surface")
    }
    speed = runs["delay"].rotation_speed.values
    assert np.any((speed[1:] == 0.0) & (speed[:-1] == 0.0))
    assert runs["delay"].attrs["label"] in ("stick_slip", "stick_slip_and_bit_bounce")
    surface = runs["surface"]
    speed = surface.rotation_speed.values
    reversals = np.flatnonzero((speed[:-1] < 0.0) & (speed[1:] >= 0.0)) + 1
    assert reversals.size > 0
    ds = DrillString()
    t = surface.time.values[reversals]
    drive = -ds.torsional_stiffness * (
        surface.bit_angle.values[reversals] - surface.attrs["rotation_speed_top"] * t
    )
    capacity = (
        eq2_cutting(ds).torque * np.maximum(surface.depth_of_cut.values[reversals], 0.0)
        + wear_flats(ds).torque
    )
    assert np.all(drive > capacity)
    assert surface.attrs["stick_fraction"] == 0.0


@pytest.mark.parametrize(
    "point", [STABLE, UNSTABLE, (5.3, 1.0), (5.2, 0.3), (9.17, 1.401), (1.0, 2.0)]
)
@pytest.mark.parametrize("model", ["original", "improved"])
def test_early_stop_never_changes_the_label(point, model):
    early, _ = simulate_point(*point, model, early_stop=True)
    full, _ = simulate_point(*point, model, early_stop=False)
    assert early == full


# a limit cycle of each law (growing until about 45 s from the kick), and stick-slip with
# bounce whose bit stays stuck for a whole half-window (ω0 = 0.5, ν = 2): the settled-
# motion stop must end the first early, with the same label and amplitudes within the
# check's 3 % (docs/model.md gives the largest change over the default maps), and must
# not take the second's equal, motionless halves for a settled motion
@pytest.mark.parametrize(
    ("point", "model", "settles"),
    [
        (UNSTABLE, "original", True),
        ((3.0, 0.3), "improved", True),
        ((0.5, 2.0), "original", False),
        ((0.5, 2.45), "original", False),
    ],
)
def test_settled_motion_stops_early_with_its_label_and_metrics(point, model, settles):
    settled, early = simulate_point(*point, model)
    label, full = simulate_point(*point, model, settle_stop=False)
    assert settled == label
    assert full["early_stop"] == 0.0
    if settles:
        assert early["early_stop"] == 2.0
        assert early["time_end"] < 55.0
    else:
        assert early["early_stop"] == 0.0
    for high, low in (("rotation_speed_max", "rotation_speed_min"),
                      ("depth_of_cut_max", "depth_of_cut_min")):  # fmt: skip
        amplitude = full[high] - full[low]
        assert abs((early[high] - early[low]) - amplitude) <= 0.03 * amplitude
    for name in ("stick_fraction", "rest_fraction", "loose_fraction"):
        assert abs(early[name] - full[name]) <= 0.03


def test_a_settled_stop_compares_at_least_the_window_it_reports():
    # a check interval that does not divide the 20 s window in halves (6 s): the halves
    # compared must cover the window whose statistics the stop reports, else its oldest
    # part goes untested (with 2 × 6 s halves the amplitude came out 7.9 % off here)
    options = {"check_interval": 6.0, "settle_checks": 1}
    settled, early = simulate_point(4.0, 0.8, "original", **options)
    label, full = simulate_point(4.0, 0.8, "original", settle_stop=False, **options)
    assert settled == label and early["early_stop"] == 2.0
    amplitude = full["rotation_speed_max"] - full["rotation_speed_min"]
    assert abs(early["rotation_speed_max"] - early["rotation_speed_min"] - amplitude) <= (
        0.03 * amplitude
    )


def test_settled_halves_are_told_from_a_growing_oscillation():
    # statistics.settled on blocks recorded from a sine of amplitude A about 10 whose
    # amplitude grows by a relative g per half-window: its extremes drift by A g from one
    # half to the next, against the allowed tol × range / (half-windows left) = tol 2A / k,
    # so with tol = 1 % it is settled for g <= 0.005 with k = 4 left, g <= 0.01 with k = 2
    from drillsweep.numerics import statistics
    from drillsweep.numerics.jit import from_python

    record_block = from_python(statistics.record_block)
    settled = from_python(statistics.settled)

    check, half, tol = 100, 10, 0.01
    t = np.arange(2 * half * check + 1) * 1e-3
    flags = np.zeros(t.size, np.int8)
    blocks = np.empty((2 * half, layout.N_BLOCK))
    verdicts = {}
    for growth in (0.0, 0.004, 0.006, 0.011):
        amplitude = 1.0 + growth * t / (half * check * 1e-3)
        signal = 10.0 + amplitude * np.sin(2 * np.pi * t / 0.1)
        for b in range(2 * half):
            record_block(blocks, b, b * check + 1, (b + 1) * check, signal, signal, signal, flags)
        verdicts[growth] = tuple(settled(blocks, 2 * half, half, k, tol, 0.03) for k in (4.0, 2.0))
    assert verdicts == {
        0.0: (True, True), 0.004: (True, True), 0.006: (False, True), 0.011: (False, False)
    }  # fmt: skip
    # each statistic lands at its index of layout.B_*, against numpy on the same states
    speed, depth, velocity = np.sin(t), np.cos(t), t
    flags[::7] = layout.F_STICK
    flags[::5] |= layout.F_LOOSE
    flags[1::3] |= layout.F_REST
    record_block(blocks, 0, 1, check, velocity, speed, depth, flags)
    part = slice(1, check + 1)
    stuck, loose = (flags & layout.F_STICK) > 0, (flags & layout.F_LOOSE) > 0
    resting = (flags & layout.F_REST) > 0
    expected = {
        layout.B_SPEED_MIN: speed[part].min(), layout.B_SPEED_MAX: speed[part].max(),
        layout.B_SPEED_SUM: speed[part].sum(), layout.B_DEPTH_MIN: depth[part].min(),
        layout.B_DEPTH_MAX: depth[part].max(), layout.B_DEPTH_SUM: depth[part].sum(),
        layout.B_VEL_MIN: velocity[part].min(), layout.B_VEL_MAX: velocity[part].max(),
        layout.B_VEL_SUM: velocity[part].sum(), layout.B_STICK: stuck[part].sum(),
        layout.B_REST: resting[part].sum(), layout.B_LOOSE: loose[part].sum(),
        layout.B_STICK_IN: (stuck[part] & ~stuck[:check]).sum(),
        layout.B_REST_IN: (resting[part] & ~resting[:check]).sum(),
        layout.B_LOOSE_IN: (loose[part] & ~loose[:check]).sum(), layout.B_COUNT: check,
    }  # fmt: skip
    assert sorted(expected) == list(range(layout.N_BLOCK))
    for index, value in expected.items():
        assert blocks[0, index] == pytest.approx(value, rel=1e-12), index


def test_numerical_failure_is_a_status_not_an_exception():
    # far beyond the stability limit of the explicit-in-time scheme (dt ω ≈ 38 > √12)
    stiff = DrillString(axial_stiffness=1e12)
    label, metrics = simulate_point(*STABLE, drillstring=stiff, dt=1e-3)
    assert label == "failed"
    assert metrics["steps"] < SolverOptions().n_steps


# ---- bad input ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("options", "field"),
    [
        ({"dt": 0.0}, "solver.dt"),
        ({"dt": -1e-3}, "solver.dt"),
        ({"duration": 10.0, "window": 20.0}, "solver.window"),
        ({"check_interval": 0.1}, "solver.check_interval"),  # > 100 per window, settling
        ({"duration": 10.0, "window": 10.0}, "solver.window"),
        ({"dt": 0.02}, "solver.dt"),  # t_n0 = 0.075 s at this point: too coarse
        ({"integrator": "euler"}, "solver.integrator"),
        ({"depth_of_cut": "helix"}, "solver.depth_of_cut"),
        ({"model": "improved", "crushing_angle": 200.0}, "model.crushing_angle"),
        ({"model": "improved", "n_rows": 0}, "model.n_rows"),
        ({"crushing_angle": 135.0}, "crushing_angle"),  # not an option of eq. 2
        ({"time_step": 1e-3}, "time_step"),
    ],
)
def test_bad_options_name_the_option(options, field):
    with pytest.raises(ParameterError, match=field.replace(".", r"\.")) as info:
        simulate_point(*STABLE, **options)
    assert "allowed" in str(info.value)


def test_unknown_law_and_bad_points_are_errors():
    with pytest.raises(ParameterError, match="model"):
        simulate_point(*STABLE, model="brittle")
    with pytest.raises(ParameterError, match="nu"):
        simulate_point(3.0, 0.0)
    with pytest.raises(ParameterError, match="omega0"):
        simulate_point(-1.0, 1.0)


def test_surface_node_index_wraps_exactly_and_stays_in_the_array():
    from drillsweep.numerics import surface
    from drillsweep.numerics.jit import from_python

    _wrap = from_python(surface.wrap)

    rng = np.random.default_rng(3)
    for m in (7, 157, 1000):
        ks = np.concatenate(
            [rng.integers(-(2**40), 2**40, 2000), np.arange(-5, 6) * m, [m - 1, -1, 0]]
        )
        for k in ks:
            assert _wrap(float(k), m) == int(k) % m, (k, m)
    # a diverging candidate state: no index outside [0, m)
    for k in (np.nan, np.inf, -np.inf, 2.0**61, -(2.0**70)):
        assert 0 <= _wrap(k, 157) < 157


def test_a_node_index_found_from_a_near_node_is_the_wrapped_one():
    from drillsweep.numerics import surface
    from drillsweep.numerics.jit import from_python
    from drillsweep.numerics.surface import NO_NODE

    node_index, wrap = from_python(surface.node_index), from_python(surface.wrap)

    rng = np.random.default_rng(4)
    for m in (7, 157, 1000):
        for _ in range(500):
            near = int(rng.integers(-(2**40), 2**40))
            k = near + int(rng.integers(-m + 1, m))  # within m of the near node
            assert node_index(float(k), m, near, near % m) == int(k) % m, (k, near, m)
            # far from it, or no node passed forward: wrap's answer
            far = near + 3 * m
            assert node_index(float(far), m, near, near % m) == far % m
            assert node_index(float(k), m, NO_NODE, 0) == int(k) % m
    for k in (np.nan, np.inf, -np.inf):  # a diverging candidate: wrap's node 0
        assert node_index(k, 157, 5, 5) == wrap(k, 157) == 0


def test_a_diverging_run_of_the_surface_formulation_fails_with_a_status():
    stiff = DrillString(axial_stiffness=1e12)  # diverges within a few steps
    label, metrics = simulate_point(
        6.0, 1.0, drillstring=stiff, depth_of_cut="surface", duration=2.0, window=1.0
    )
    assert label == "failed"


def test_the_improved_law_starts_from_its_own_equilibrium():
    # no kick at all: only the sawtooth's own ripple moves the bit (a few 1e-5 rad/s at
    # a chip rate of kHz); from eq. 2's equilibrium instead, the missing half of the mean
    # cutting force kicks the bit by 0.07 rad/s
    run = simulate(6.0, 1.0, "improved", kick=1.0, duration=60.0, window=20.0, early_stop=False)
    speed = run.attrs["rotation_speed_top"]
    assert np.max(np.abs(run.rotation_speed.values - speed)) < 1e-4
    off = simulate(6.0, 1.0, "improved", kick=1.0, stationary_state="eq2", duration=10.0,
                   window=5.0, early_stop=False)  # fmt: skip
    assert np.max(np.abs(off.rotation_speed.values - speed)) > 1e-2


def test_the_improved_law_linearises_its_mean_cutting_force():
    law = ImprovedLaw()
    assert law.mean_factor == 0.5
    root = rightmost_root(*STABLE, law=law)
    # the mean force of a peak-2 sawtooth is eq. 2's: the original law's root
    assert rightmost_root(*STABLE, law=ImprovedLaw(sawtooth_peak=2.0)) == pytest.approx(
        rightmost_root(*STABLE), rel=1e-12
    )
    assert root != pytest.approx(rightmost_root(*STABLE))


@pytest.mark.parametrize("point", [UNSTABLE, (2.349, 0.062), (4.0, 0.3)])
def test_axial_rest_engages_and_holds_instead_of_chattering(point):
    # oscillating cells whose axial velocity reaches zero: the bit rests on its wear flats
    # for a share of the window that the step does not change, and while it rests the
    # weight on bit (the flats' reaction) moves smoothly, never by W_f from step to step
    ds = DrillString()
    runs = [
        simulate(*point, dt=dt, duration=60.0, window=20.0, early_stop=False)
        for dt in (1e-3, 2.5e-4)
    ]
    fractions = [run.attrs["rest_fraction"] for run in runs]
    assert fractions[0] > 0.2
    assert fractions[0] == pytest.approx(fractions[1], abs=0.005)
    amplitudes = [
        0.5 * (run.attrs["rotation_speed_max"] - run.attrs["rotation_speed_min"]) for run in runs
    ]
    assert amplitudes[0] == pytest.approx(amplitudes[1], rel=0.05)
    run = runs[0]
    resting = run.resting.values
    held = resting[1:] & resting[:-1]
    assert held.sum() > 1000
    assert np.max(np.abs(np.diff(run.weight_on_bit.values))[held]) < 1e-3 * wear_flats(ds).weight


@pytest.mark.parametrize("dt", [1e-3, 1.25e-4])
@pytest.mark.parametrize("point", [(3.6, 0.3), (3.0, 1.0), (2.5, 0.5)])
def test_the_wear_flats_carry_w_f_whenever_the_bit_moves_down(point, dt):
    # eq. 7: a bit in contact that moves down (U̇ > 0) carries W_c + W_f, one that moves up
    # W_c alone. The weight on bit of the time series comes from each step's end
    # accelerations, so a step solved with the flats on the wrong side of U̇ = 0 shows as
    # a weight without W_f while the bit sinks (or with it while the bit rises). In
    # the improved model's oscillations the bit passes through U̇ ≈ 0 thousands of
    # times, with a force that jumps at every chip
    ds = DrillString()
    run = simulate(*point, "improved", dt=dt, duration=20.0, window=5.0, early_stop=False)
    v, d = run.axial_velocity.values[1:], run.depth_of_cut.values[1:]
    free = ~run.resting.values[1:] & ~run.stuck.values[1:] & (d > 0)
    cutting_peak = eq2_cutting(ds).weight * d  # S ≤ 1: the cutting weight's bound
    weight = run.weight_on_bit.values[1:]
    sinking, rising = free & (v > 0), free & (v < 0)
    assert sinking.sum() > 1000 and run.attrs["rest_fraction"] > 0.02
    assert np.all(weight[sinking] >= wear_flats(ds).weight * (1 - 1e-9))
    assert np.all(weight[rising] <= cutting_peak[rising] * (1 + 1e-9) + 1e-6)


@pytest.mark.parametrize("rest_torque", ["proportional", "full"])
def test_friction_torque_at_rest_is_the_share_of_t_f_the_flats_carry(rest_torque):
    # read off the time series, which holds the forces from the equations of motion at
    # each step's end accelerations: while the bit turns at axial rest the flats carry
    # α W_f = W − W_c; eq. 8's friction torque is then α T_f (proportional) or T_f (full)
    ds = DrillString()
    run = simulate(*UNSTABLE, rest_torque=rest_torque, duration=30.0, window=10.0,
                   early_stop=False)  # fmt: skip
    turning = run.resting.values & ~run.stuck.values & (run.rotation_speed.values > 0)
    held = turning[1:] & turning[:-1]
    assert held.sum() > 1000
    d = run.depth_of_cut.values[1:][held]
    share = (run.weight_on_bit.values[1:][held] - eq2_cutting(ds).weight * d) / (
        wear_flats(ds).weight
    )
    friction = (run.torque_on_bit.values[1:][held] - eq2_cutting(ds).torque * d) / (
        wear_flats(ds).torque
    )
    assert 0.05 < share.mean() < 0.95  # the flats carry part of W_f, not all or none
    expected = share if rest_torque == "proportional" else np.ones_like(share)
    np.testing.assert_allclose(friction, expected, atol=1e-6)


def test_a_bit_resting_at_zero_depth_of_cut_stays_on_its_wear_flats():
    # in the stick band the bit rests axially while it turns for longer than a blade
    # sector, and then meets the rock its own blades cut at the same height: d = 0
    # exactly. Its wear flats still carry the load (contacts.in_contact), so it stays at
    # rest and in contact, with the friction torque of the share α W_f the flats carry.
    # Read as out of contact, that state alternated every step between rest and loss of
    # contact (4 568 alternations in this run), the flats' reaction and friction torque
    # acting in every other step
    ds = DrillString()
    run = simulate(0.5578, 1.2319, duration=40.0, window=10.0, early_stop=False)
    rest, off = run.resting.values, run.off_bottom.values
    d = run.depth_of_cut.values
    at_zero = rest & (d == 0.0) & ~run.stuck.values & (run.rotation_speed.values > 0)
    assert at_zero.sum() > 1000
    assert not off[at_zero].any()
    alternations = off[1:] & off[:-1] & (rest[1:] != rest[:-1])
    assert alternations.sum() <= 2
    held = at_zero[1:] & at_zero[:-1]
    share = run.weight_on_bit.values[1:][held] / wear_flats(ds).weight
    friction = run.torque_on_bit.values[1:][held] / wear_flats(ds).torque
    assert 0.05 < share.mean() < 0.999
    np.testing.assert_allclose(friction, share, atol=1e-9)
    # stuck as well, the bit holds on its flats within the capacity T_f of a stuck bit
    stuck = rest & run.stuck.values & (d == 0.0)
    assert stuck.sum() > 50 and not off[stuck].any()
    assert np.all(np.abs(run.torque_on_bit.values[stuck]) <= wear_flats(ds).torque * (1 + 1e-9))


def _rock_at(level_angle, angle, position, lo, hi, k, sector):
    """The deepest bit position at the angles level_angle − m sector, m ≥ 0, over the
    steps before step k − 1 (positions interpolated linearly in the angle), or NaN."""
    level = level_angle - np.floor((level_angle - lo[: k - 1]) / sector) * sector
    j = np.flatnonzero(
        (lo[: k - 1] <= level_angle) & (level <= hi[: k - 1]) & (hi[: k - 1] > lo[: k - 1])
    )
    if j.size == 0:
        return math.nan
    w = (level[j] - angle[j]) / (angle[j + 1] - angle[j])
    return np.max(position[j] + w * (position[j + 1] - position[j]))


def _excess_over_deepest_pass(run, n_blades, dt=1e-3, nodes_per_step=2.0):
    """max over samples of d(t) − n (U(t) − R(Φ(t))), relative to d0.

    R is the rock rebuilt from the time series alone: at each node of the surface's
    grid (node angles q Δθ, Δθ from the solver's rule in ``solver.py``), the deepest bit
    position at any earlier pass of any blade over it (angles modulo one blade sector,
    positions interpolated at the crossings), and linear between nodes. The grid is
    the formulation's own discretisation: between nodes, where the bit's position
    against its angle is steep (it turns slowly, near stick, while moving axially), no
    finer reconstruction is what the formulation claims."""
    angle, position, depth = (run[v].values for v in ("bit_angle", "bit_position", "depth_of_cut"))
    sector = 2 * math.pi / n_blades
    nodes = max(8, math.ceil(sector / (run.attrs["rotation_speed_top"] * dt) * nodes_per_step))
    spacing = sector / nodes
    lo = np.minimum(angle[:-1], angle[1:])
    hi = np.maximum(angle[:-1], angle[1:])
    excess = []
    for k in range(len(angle) // 2, len(angle), 7):
        target = angle[k] - sector  # where the previous blade was over this rock point
        left = math.floor(target / spacing) * spacing
        w = (target - left) / spacing
        rock = (1 - w) * _rock_at(left, angle, position, lo, hi, k, sector) + w * _rock_at(
            left + spacing, angle, position, lo, hi, k, sector
        )
        if math.isfinite(rock):
            excess.append(depth[k] - n_blades * (position[k] - rock))
    assert len(excess) > 1000
    return max(excess) / _stationary_depth(run)


def test_the_bottom_hole_surface_bounds_the_depth_of_cut_through_stick_and_bounce():
    # at a point of stick-slip and bit-bounce: (i) no penetration while stuck; (ii) the
    # rock is the deepest pass of any blade, so the depth of cut is n times the bit's
    # height over the deepest earlier pass at its angle, rebuilt from the time series
    # on the surface's node grid (to 1e-8 d0 seen); eq. 6 on the bit's own history
    # (delay) measures against positions held while lifted off and exceeds it by tens
    # of d0
    ds = DrillString()
    runs = {
        depth_of_cut: simulate(
            0.8, 2.0, duration=60.0, window=20.0, early_stop=False, depth_of_cut=depth_of_cut
        )  # fmt: skip
        for depth_of_cut in ("surface", "delay")
    }
    run = runs["surface"]
    assert run.attrs["stick_fraction"] > 0.05 and run.attrs["loose_fraction"] > 0.05
    assert np.all(run.axial_velocity.values[run.stuck.values] <= 0.0)
    assert _excess_over_deepest_pass(run, ds.n_blades) < 1e-6
    assert _excess_over_deepest_pass(runs["delay"], ds.n_blades) > 1.0
    # the hole deepens at the feed on average, which the bit's own window mean need not
    assert run.attrs["penetration_rate"] == pytest.approx(run.attrs["feed_velocity_top"], rel=0.2)


def test_a_perturbation_decaying_too_slowly_to_die_out_is_stationary_by_its_decay():
    # just right of the linear boundary the kick decays at a few hundredths per second:
    # still above the tolerance after 60 s, its decay between the halves of the window
    # is measured at the linear theory's rate (a second method), and labels it stationary
    from drillsweep.labels import DECAY_RATE

    point = (5.2387, 1.0)
    growth = rightmost_root(*point).real
    assert -0.1 < growth < -DECAY_RATE
    label, metrics = simulate_point(*point)
    assert metrics["deviation_second_half"] > SolverOptions().stationary_tolerance
    rate = math.log(metrics["deviation_second_half"] / metrics["deviation_first_half"]) / (
        0.5 * metrics["window_length"]
    )
    assert rate == pytest.approx(growth, rel=0.1)
    assert label == "stationary"
    # the rule's rate is an option: asking for a faster decay leaves the run oscillating
    assert simulate_point(*point, decay_rate=0.1)[0] == "oscillating"
    # left of the boundary the kick grows into a limit cycle: not stationary
    assert rightmost_root(5.18, 1.0).real > 0
    assert simulate_point(5.18, 1.0)[0] == "oscillating"


@pytest.mark.parametrize("point", [(3.794, 2.0814), (5.3543, 1.2442), (4.0251, 0.4686)])
def test_fast_cutter_rows_leave_no_alias_in_a_linearly_stable_cell(point):
    # cells that the linear theory calls stable, where the exact step mean of the
    # sawtooth (a box filter) let an alias of the chips hold the depth of cut off d0 by
    # more than the stationary tolerance for the whole run at dt = 1 ms; blending the
    # rows whose chips take few steps into their mean removes it, as halving the step does
    assert rightmost_root(*point, law=ImprovedLaw()).real < 0
    exact = {"resolved_chip_steps": 0.0, "chip_cutoff": 0.0}
    label, metrics = simulate_point(*point, "improved", **exact)
    assert label == "oscillating"
    assert metrics["deviation_second_half"] > 1e-3
    assert metrics["deviation_second_half"] == pytest.approx(
        metrics["deviation_first_half"], rel=0.1
    )
    label, metrics = simulate_point(*point, "improved")
    assert label == "stationary" and metrics["deviation_second_half"] < 1e-3
    label, metrics = simulate_point(*point, "improved", dt=5e-4, **exact)
    assert label == "stationary"


def test_the_improved_law_at_the_default_step_is_its_own_answer_at_an_eighth_of_it():
    # an oscillating cell of the stick band where the bit rests on its wear flats for
    # 60 % of the window: the rows whose chips break slower than the cutoff keep their
    # sawtooth, and 1 ms resolves each of their chips with 62 steps or more. A cutoff of
    # 62.5 Hz keeps rows that 1 ms resolves with 16 steps per chip, and the amplitude of
    # the rotation speed then moves by 5 % from dt to dt/8 (docs/model.md, reading 3)
    def amplitude_and_rest(dt, **options):
        _, metrics = simulate_point(1.085, 0.839, "improved", dt=dt, **options)
        return metrics["rotation_speed_max"] - metrics["rotation_speed_min"], metrics[
            "rest_fraction"
        ]

    coarse, fine = amplitude_and_rest(1e-3), amplitude_and_rest(1.25e-4)
    assert coarse[1] > 0.5
    assert coarse[0] == pytest.approx(fine[0], rel=0.01)
    assert coarse[1] == pytest.approx(fine[1], abs=0.01)
    coarse, fine = (amplitude_and_rest(dt, chip_cutoff=62.5) for dt in (1e-3, 1.25e-4))
    assert abs(coarse[0] / fine[0] - 1.0) > 0.03


def test_run_many_gives_each_point_the_metrics_of_run_to_the_last_bit():
    # the sweep's path (run_many: checked once, no label) against run's, over points of
    # several labels, both laws, and a drill string on which every run fails
    from drillsweep.solver import Simulator

    options = SolverOptions(duration=6.0, window=2.0)
    points = (STABLE, (2.934, 1.099), (0.6, 1.2), (1.5, 2.1), (9.0, 0.2))
    omega0, nu = (np.array(axis) for axis in zip(*points, strict=True))
    for drillstring in (DrillString(), DrillString(axial_stiffness=1e12)):
        for law in (None, ImprovedLaw()):
            statuses, metrics = Simulator(drillstring, law, options).run_many(omega0, nu)
            single = Simulator(drillstring, law, options)  # a fresh one: no state shared
            for k, point in enumerate(points):
                result = single.run(*point)
                assert statuses[k] == result.status
                assert np.array_equal(metrics[k].view(np.int64), result.metrics.view(np.int64))
            assert (statuses == 0).all() == (drillstring.axial_stiffness < 1e12)


@pytest.mark.parametrize(
    ("omega0", "nu", "field"),
    [((1.0, 0.0), (1.0, 1.0), "omega0"), ((1.0, 2.0), (1.0, 0.0), "nu"),
     ((1.0, 2.0), (1.0, np.nan), "nu"), ((1.0, 2.0), (1.0,), "nu"),
     ((1.0, 1e3), (1.0, 1.0), "solver.dt"), (((1.0, 2.0),), ((1.0, 1.0),), "omega0")],
)  # fmt: skip
def test_run_many_checks_every_point_before_the_first_run(omega0, nu, field):
    from drillsweep.solver import Simulator

    simulator = Simulator(options=SolverOptions(duration=1.0, window=0.5))
    with pytest.raises(ParameterError) as raised:
        simulator.run_many(np.array(omega0), np.array(nu))
    assert raised.value.field == field
    assert simulator.kernel_seconds == 0.0  # nothing ran


@pytest.mark.slow  # a kernel of its own, compiled here
def test_the_surfaces_exact_moves_give_the_look_ups_they_replace():
    # the implicit step moves the look-up of a step-averaged law along its derivative
    # instead of repeating it; the surface formulation (EXACT_MOVE) takes the move at
    # any size within a piece. The same kernel with the moves limited as for the delay
    # repeats every larger look-up: over the first 3 s of a stick-slip cell of the
    # improved law (its rows' chips slow, so the factors move in most steps) the two runs
    # differ, so the moves were taken, and by rounding only, contact events and all
    import types

    from numba import njit

    from drillsweep.numerics import kernel, linear_acceleration, surface
    from drillsweep.numerics.jit import CONTRACT
    from drillsweep.solver import Simulator

    law = ImprovedLaw()
    names = ("NAME", "start", "depth", "same_piece", "commit")
    limited = types.SimpleNamespace(
        **{name: getattr(surface, name) for name in names}, EXACT_MOVE=False
    )
    options = SolverOptions(duration=3.0, window=1.0, early_stop=False)
    exact, repeated = Simulator(law=law, options=options), Simulator(law=law, options=options)
    step = linear_acceleration.make(law.parts, limited)
    repeated._kernel = njit(error_model="numpy", _nrt=False, fastmath=CONTRACT)(
        kernel._assemble(law.parts, step, limited)
    )
    point = (0.6156, 1.4166)
    runs = []
    for simulator in (exact, repeated):
        simulator.run(*point)
        runs.append(simulator.trajectory())
    events = runs[0].stuck.values | runs[0].resting.values | runs[0].off_bottom.values
    assert events.mean() > 0.1  # the moves are taken through contact events
    differs = False
    for name in ("rotation_speed", "axial_velocity", "depth_of_cut", "bit_angle"):
        a, b = runs[0][name].values, runs[1][name].values
        differs |= not np.array_equal(a, b)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-10 * np.max(np.abs(a)))
    assert differs
