"""Coarse steps in smooth phases (``solver.coarse_steps``): the same method at a longer
step, stored steps filled with its own interpolant, the fine step near every switch."""

import numpy as np
import pytest
from conftest import speed_error

from drillsweep import DrillString, ParameterError, simulate, simulate_point
from drillsweep.numerics import breaks
from drillsweep.numerics.jit import from_python
from drillsweep.outputs import METRIC_INDEX
from drillsweep.solver import Simulator, SolverOptions

# the ring's pieces, called from Python through their twins (numerics/jit.py)
meets_break = from_python(breaks.meets_break)
record = from_python(breaks.record)
changes_sign_class = from_python(breaks.changes_sign_class)

STABLE = (7.336, 0.6416)  # Table 2, parameter 1: smooth, no switch after the kick
UNSTABLE = (2.934, 1.099)  # Table 2, parameter 3: a limit cycle through axial rest
SMOOTH = {"duration": 4.0, "window": 1.0, "early_stop": False, "depth_of_cut": "delay"}


@pytest.fixture(scope="module")
def reference():
    ref_dt = 2.5e-5
    return simulate(*STABLE, integrator="rk4", **{**SMOOTH, "dt": ref_dt}), ref_dt


@pytest.mark.slow  # coarse steps of the delay formulation, and an RK4 reference
def test_a_smooth_run_takes_only_coarse_steps_of_second_order_in_their_length(reference):
    ref, ref_dt = reference
    dt = 5e-4
    lengths, errors = [], []
    for coarse in (2, 4, 8):
        run = simulate(*STABLE, dt=dt, coarse_steps=coarse, **SMOOTH)
        assert run.attrs["coarse_fraction"] == 1.0  # every stored step lies in a coarse one
        lengths.append(coarse * dt)
        errors.append(speed_error(run, ref, ref_dt))
        # the same method as steps of dt = h throughout: same error, to within the
        # interpolant's share at the stored steps inside
        fine = simulate(*STABLE, dt=coarse * dt, **SMOOTH)
        assert errors[-1] == pytest.approx(speed_error(fine, ref, ref_dt), rel=0.3)
    order = np.polyfit(np.log(lengths), np.log(errors), 1)[0]
    assert order == pytest.approx(2.0, abs=0.1)


@pytest.mark.slow  # the integrator's own coarse steps: a kernel variant of their own
@pytest.mark.parametrize("depth_of_cut", ["delay", "surface"])
def test_the_stored_steps_inside_a_coarse_step_lie_on_the_methods_cubic(depth_of_cut):
    """The cubic of a step whose acceleration is linear is the Hermite cubic through its
    ends' positions and velocities: computed here from the stored ends alone."""
    coarse = 4
    run = simulate(*STABLE, coarse_steps=coarse, **{**SMOOTH, "depth_of_cut": depth_of_cut})
    assert run.attrs["coarse_fraction"] == 1.0
    h = coarse * float(run.time[1])
    for x_name, v_name in (("bit_position", "axial_velocity"), ("bit_angle", "rotation_speed")):
        x, v = run[x_name].values, run[v_name].values
        x0, v0, x1, v1 = x[:-1:coarse], v[:-1:coarse], x[coarse::coarse], v[coarse::coarse]
        for k in range(1, coarse):
            s = k / coarse
            h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, 3 * s**2 - 2 * s**3, s**3 - s**2  # fmt: skip # noqa: E501
            hermite = h00 * x0 + h10 * h * v0 + h01 * x1 + h11 * h * v1
            slope = ((6 * s**2 - 6 * s) * (x0 - x1) + (3 * s**2 - 4 * s + 1) * h * v0
                     + (3 * s**2 - 2 * s) * h * v1) / h  # fmt: skip
            n = hermite.size
            scale = np.max(np.abs(np.diff(x)))  # one step's change
            assert np.max(np.abs(x[k::coarse][:n] - hermite)) < 1e-6 * scale
            assert np.max(np.abs(v[k::coarse][:n] - slope)) < 1e-9 * np.max(np.abs(v))


@pytest.mark.slow  # the integrator's own coarse steps: a kernel variant of their own
def test_a_limit_cycle_through_axial_rest_keeps_its_motion_with_coarse_steps():
    label, fine = simulate_point(*UNSTABLE)
    coarse_label, coarse = simulate_point(*UNSTABLE, coarse_steps=4)
    # coarse between the rests, the fine step around them
    assert 0.2 < coarse["coarse_fraction"] < 0.9
    assert fine["coarse_fraction"] == 0.0
    assert coarse_label == label == "oscillating"
    assert fine["rest_fraction"] > 0.2
    assert coarse["rest_fraction"] == pytest.approx(fine["rest_fraction"], abs=0.03)
    for high, low in (("rotation_speed_max", "rotation_speed_min"),
                      ("depth_of_cut_max", "depth_of_cut_min")):  # fmt: skip
        amplitude = fine[high] - fine[low]
        assert coarse[high] - coarse[low] == pytest.approx(amplitude, rel=0.03)
    # fewer evaluations of the bit-rock force per stored step
    assert coarse["force_evaluations_per_step"] < 0.9 * fine["force_evaluations_per_step"]


@pytest.mark.slow  # the improved law's kernel with coarse steps
def test_the_sawtooth_law_takes_steps_of_dt_whatever_coarse_steps_says():
    """Its forces average the chips over the angle a step turns (reading 3)."""
    _, fine = simulate_point(*UNSTABLE, model="improved")
    _, coarse = simulate_point(*UNSTABLE, model="improved", coarse_steps=4)
    assert coarse["coarse_fraction"] == 0.0
    assert coarse == fine  # the same run, to the last bit


def test_coarse_steps_resolve_the_delay_and_divide_the_check_interval():
    ds = DrillString()
    rotation_speed = 2 * np.pi / (ds.n_blades * 0.05)  # t_n0 = 50 ms
    # dt = 1 ms resolves it by 50 steps: 5 steps of dt give the 10 of min_steps_per_delay
    assert SolverOptions(coarse_steps=8).coarse_at(rotation_speed, ds) == 5
    assert SolverOptions(coarse_steps=8, early_stop=False).coarse_at(rotation_speed, ds) == 5
    assert SolverOptions(coarse_steps=3).coarse_at(rotation_speed, ds) == 2  # 1000 % 3 != 0
    assert SolverOptions(coarse_steps=3, early_stop=False).coarse_at(rotation_speed, ds) == 3
    assert SolverOptions(coarse_steps=4, dt=5e-3).coarse_at(rotation_speed, ds) == 1


@pytest.mark.parametrize(
    "options",
    [{"coarse_steps": 0}, {"coarse_steps": 2.5}, {"coarse_steps": 4, "integrator": "rk4"}],
)
def test_bad_coarse_steps_name_the_option(options):
    with pytest.raises(ParameterError, match=r"solver\.coarse_steps"):
        SolverOptions(**options)


@pytest.mark.slow  # the integrator's own coarse steps: a kernel variant of their own
def test_coarse_steps_are_recorded_in_the_run():
    sim = Simulator(options=SolverOptions(coarse_steps=4, **SMOOTH))
    result = sim.run(*STABLE)
    assert result.metrics[METRIC_INDEX["coarse_fraction"]] == 1.0
    assert result.metrics[METRIC_INDEX["force_evaluations_per_step"]] < 0.3


@pytest.mark.parametrize(
    "method",
    [
        pytest.param({"coarse_method": "linear_acceleration"}, marks=pytest.mark.slow),
        {"coarse_method": "rk4", "coarse_after_events": True},  # between the rests too
    ],
)
@pytest.mark.parametrize(
    "point, stop",
    [(STABLE, 1.0), (UNSTABLE, 2.0)],  # the perturbation dies out; settles
)
def test_the_early_stops_fire_at_check_interval_ends_with_coarse_steps(point, stop, method):
    """A coarse step never crosses the end of a check interval, where both stops test."""
    label, fine = simulate_point(*point)
    coarse_label, coarse = simulate_point(*point, coarse_steps=4, **method)
    assert coarse["early_stop"] == fine["early_stop"] == stop
    assert coarse_label == label
    check_steps = SolverOptions().check_steps
    assert coarse["steps"] % check_steps == 0
    assert coarse["steps"] < SolverOptions().n_steps
    assert coarse["coarse_fraction"] > 0.5


@pytest.mark.slow  # the integrator's own coarse steps: a kernel variant of their own
def test_a_point_whose_delay_allows_no_coarse_step_runs_as_with_steps_of_dt():
    # dt = 5 ms resolves t_n0 = 75 ms by 15 steps: a step of 2 dt would resolve it by 7.5
    options = {"dt": 5e-3, "duration": 20.0, "window": 5.0}
    _, fine = simulate_point(*STABLE, **options)
    _, coarse = simulate_point(*STABLE, coarse_steps=4, **options)
    assert coarse["coarse_fraction"] == 0.0
    for name, value in fine.items():
        assert coarse[name] == pytest.approx(value, rel=1e-12, abs=1e-300), name


@pytest.mark.slow  # the integrator's own coarse steps: a kernel variant of their own
def test_inside_a_coarse_step_the_surface_the_blade_meets_is_linear_in_time():
    """The filled depth of cut is n U − (that surface): n U − d has no curvature inside a
    coarse step, while U and d themselves do."""
    coarse = 4
    run = simulate(*STABLE, coarse_steps=coarse, **SMOOTH)
    blades = DrillString().n_blades
    back = blades * run.bit_position.values - run.depth_of_cut.values
    n = (back.size - 1) // coarse * coarse
    pieces = back[: n + 1]
    for k in range(1, coarse):  # second differences at the stored steps inside
        inside = pieces[k:n:coarse]
        before, after = pieces[k - 1 : n : coarse], pieces[k + 1 : n + 1 : coarse]
        curvature = np.abs(after - 2 * inside + before)
        assert np.max(curvature) < 1e-9 * np.max(np.abs(np.diff(back)))
    # across the ends of coarse steps the surface does bend (it is U a blade sector ago)
    ends = pieces[coarse:n:coarse]
    after, before = pieces[coarse + 1 : n + 1 : coarse], pieces[coarse - 1 : n - 1 : coarse]
    bend = np.abs(after - 2 * ends + before)
    assert np.max(bend) > 1e-6 * np.max(np.abs(np.diff(back)))


# ---- the higher-order coarse step (solver.coarse_method = rk4) ------------------------
RK4_COARSE = {"coarse_method": "rk4"}


@pytest.mark.slow  # the delay formulation's RK4 coarse steps, and an RK4 reference
def test_higher_order_coarse_steps_keep_their_error_as_they_lengthen(reference):
    """RK4 over m steps of dt: far closer to the reference than the fine steps of dt, and
    no worse at 8 dt than at 2 dt (a second-order coarse step loses 16× there). What is
    left is the fine steps' error where the bit meets the kick's kinks (the first blade
    sectors after t = 0), which the coarse steps leave to them."""
    ref, ref_dt = reference
    dt = 5e-4
    fine = speed_error(simulate(*STABLE, dt=dt, **SMOOTH), ref, ref_dt)
    errors = {}
    for coarse in (2, 4, 8):
        run = simulate(*STABLE, dt=dt, coarse_steps=coarse, **RK4_COARSE, **SMOOTH)
        assert run.attrs["coarse_fraction"] > 0.97
        errors[coarse] = speed_error(run, ref, ref_dt)
        assert errors[coarse] < 0.1 * fine
    assert errors[8] < 2.0 * errors[2]


def _accelerations(run, point):
    """(Ü, Φ̈) at the stored steps, from the weight and torque on bit (motion.reactions)."""
    ds = DrillString()
    steady = Simulator().stationary(*point)
    t = run.time.values
    axial = (
        steady.weight_on_bit
        - ds.axial_damping * run.axial_velocity.values
        - ds.axial_stiffness * (run.bit_position.values - steady.feed_velocity * t)
        - run.weight_on_bit.values
    ) / ds.mass
    torsional = (
        -ds.torsional_damping * run.rotation_speed.values
        - ds.torsional_stiffness * (run.bit_angle.values - steady.rotation_speed * t)
        - run.torque_on_bit.values
    ) / ds.inertia
    return axial, torsional


@pytest.mark.parametrize("depth_of_cut", [pytest.param("delay", marks=pytest.mark.slow), "surface"])
def test_the_stored_steps_inside_a_higher_order_coarse_step_lie_on_the_quintic(depth_of_cut):
    """The quintic Hermite interpolant of each coarse step's ends (positions, velocities,
    accelerations), built here from the stored ends alone, past the kick's kinks, where
    every step is a coarse one."""
    coarse = 4
    options = {**SMOOTH, "depth_of_cut": depth_of_cut, "coarse_steps": coarse, **RK4_COARSE}
    run = simulate(*STABLE, **options)
    h = coarse * float(run.time[1])
    acc_u, acc_phi = _accelerations(run, STABLE)
    first = int(0.5 / float(run.time[1])) // coarse * coarse  # 0.5 s: past the kinks
    for x_name, v_name, a in (
        ("bit_position", "axial_velocity", acc_u),
        ("bit_angle", "rotation_speed", acc_phi),
    ):
        x, v = run[x_name].values[first:], run[v_name].values[first:]
        a = a[first:]
        n = (x.size - 1) // coarse
        x0, v0, a0 = x[: n * coarse : coarse], v[: n * coarse : coarse], a[: n * coarse : coarse]
        x1, v1, a1 = x[coarse::coarse][:n], v[coarse::coarse][:n], a[coarse::coarse][:n]
        scale = np.max(np.abs(np.diff(x)))  # one step's change
        for k in range(1, coarse):
            s = k / coarse
            # the basis of the quintic Hermite interpolant on [0, 1]
            h0 = 1 - 10 * s**3 + 15 * s**4 - 6 * s**5
            h1 = s - 6 * s**3 + 8 * s**4 - 3 * s**5
            h2 = 0.5 * s**2 - 1.5 * s**3 + 1.5 * s**4 - 0.5 * s**5
            quintic = (h0 * x0 + h1 * h * v0 + h2 * h * h * a0
                       + (1 - h0) * x1 + (-4 * s**3 + 7 * s**4 - 3 * s**5) * h * v1
                       + (0.5 * s**3 - s**4 + 0.5 * s**5) * h * h * a1)  # fmt: skip
            assert np.max(np.abs(x[k::coarse][:n] - quintic)) < 1e-9 * scale


@pytest.mark.parametrize("after_events", [False, True])
def test_a_limit_cycle_through_axial_rest_keeps_its_motion_with_higher_order_coarse_steps(
    after_events,
):
    """By default the coarse steps end at the run's first contact event (here the first
    axial rest, after the vibration has grown from the kick); after it too, they are
    taken between the rests, clear of the rests' images in the history."""
    label, fine = simulate_point(*UNSTABLE)
    coarse_label, coarse = simulate_point(
        *UNSTABLE, coarse_steps=4, coarse_after_events=after_events, **RK4_COARSE
    )
    if after_events:
        assert 0.2 < coarse["coarse_fraction"] < 0.9
    else:  # the growth from the kick, before the first rest
        assert 0.0 < coarse["coarse_fraction"] < 0.2
    assert coarse_label == label == "oscillating"
    assert coarse["rest_fraction"] == pytest.approx(fine["rest_fraction"], abs=0.03)
    for high, low in (("rotation_speed_max", "rotation_speed_min"),
                      ("depth_of_cut_max", "depth_of_cut_min")):  # fmt: skip
        amplitude = fine[high] - fine[low]
        assert coarse[high] - coarse[low] == pytest.approx(amplitude, rel=0.03)


@pytest.mark.slow  # the improved law's kernel with RK4 coarse steps
def test_the_sawtooth_takes_higher_order_coarse_steps_only_where_its_rows_act_by_their_mean():
    """At the stable point every row's chips are fast enough to act by their mean force,
    and the run takes coarse steps; where no row ever does (a chip cutoff far above any
    chip rate), it takes none, and is the run of steps of dt to the last bit."""
    _, smooth = simulate_point(*STABLE, model="improved", coarse_steps=4, **RK4_COARSE)
    assert smooth["coarse_fraction"] > 0.9
    resolved = {"chip_cutoff": 1e6, "resolved_chip_steps": 0.0}
    _, fine = simulate_point(*STABLE, model="improved", **resolved)
    _, coarse = simulate_point(*STABLE, model="improved", coarse_steps=4, **RK4_COARSE, **resolved)
    assert coarse["coarse_fraction"] == 0.0
    assert coarse == fine


@pytest.mark.slow  # the unity sawtooth's kernel with RK4 coarse steps
def test_the_unity_sawtooth_takes_the_original_laws_higher_order_coarse_steps():
    """With S ≡ 1 the rows add up to eq. 2 (the invariant of tests/test_kernel.py), and
    the coarse steps are taken where the original law takes them."""
    options = {**SMOOTH, "depth_of_cut": "surface", "coarse_steps": 4, **RK4_COARSE}
    unity = simulate(*STABLE, model="improved", sawtooth="unity", **options)
    original = simulate(*STABLE, **options)
    assert unity.attrs["coarse_fraction"] == original.attrs["coarse_fraction"] > 0.9
    for name in ("rotation_speed", "bit_position", "depth_of_cut"):
        scale = np.max(np.abs(original[name].values))
        np.testing.assert_allclose(unity[name].values, original[name].values, atol=1e-9 * scale)


def test_a_bad_coarse_method_names_the_option():
    with pytest.raises(ParameterError, match=r"solver\.coarse_method"):
        SolverOptions(coarse_method="rk45")
    with pytest.raises(ParameterError, match=r"solver\.coarse_after_events"):
        SolverOptions(coarse_after_events="yes")


def test_the_ring_of_events_finds_their_images_one_and_two_sectors_on():
    """``breaks.meets_break`` on its own: the kick's images, an event's first two images
    and not its third, and a refusal where an event the ring has overwritten could still
    have images ahead."""
    sector = 1.0
    events = np.zeros(breaks.EVENT_FIELDS * breaks.EVENT_SLOTS)
    kick = 0.0
    lost = -np.inf

    def meets(count, lost_hi, start, end):
        return meets_break(events, count, lost_hi, start, end, kick, sector, 0.0)

    assert meets(0, lost, 2.9, 3.1)  # the kick's third image
    assert meets(0, lost, 3.9, 4.1)  # its fourth, the last one avoided (KICK_LEVELS = 4)
    assert not meets(0, lost, 4.2, 4.4)  # between its images
    assert not meets(0, lost, 4.9, 5.1)  # its fifth
    count, lost = record(events, 0, lost, 10.30, 10.31)  # an event between two steps
    assert meets(count, lost, 11.2, 11.305)  # its first image
    assert meets(count, lost, 12.309, 12.4)  # its second
    assert not meets(count, lost, 13.2, 13.4)  # its third, smooth enough for RK4
    assert not meets(count, lost, 11.32, 11.5)
    # fill the ring with later events at 20.0 ..; the one at 10.3 is overwritten, and the
    # largest angle lost is kept: a step its images could still meet is refused
    for k in range(breaks.EVENT_SLOTS):
        count, lost = record(events, count, lost, 20.0 + 0.01 * k, 20.0 + 0.01 * k)
    assert lost == 10.31
    assert meets(count, lost, 12.2, 12.35)  # the lost event's second image
    assert not meets(count, lost, 12.5, 12.6)  # past the lost one's, short of the kept ones'
    assert meets(count, lost, 21.2, 21.3)  # a kept event's image
    assert not meets(count, lost, 40.5, 40.6)  # beyond every image of every event


@pytest.mark.parametrize(
    "before, after, changes",
    [(1.0, 0.0, True), (0.0, 0.0, False), (-1.0, 1.0, True), (2.0, 1.0, False)],
)
def test_a_stop_a_start_and_a_reversal_are_events(before, after, changes):
    assert changes_sign_class(before, after) == changes
