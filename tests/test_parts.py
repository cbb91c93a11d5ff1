"""The kernel's building blocks against independent computations.

The step-averaged sawtooth of the improved law against its integral summed one chip at
a time; the delayed look-up and the bottom-hole surface, and
the derivatives the kernel moves them by, against evaluations at nearby angles.
"""

import math

import numpy as np
import pytest

from drillsweep import DrillString
from drillsweep.laws import ImprovedLaw, improved, original
from drillsweep.numerics import delay, layout, surface
from drillsweep.numerics.jit import from_python

# the pieces called from Python here, through their twins (numerics/jit.py)
delayed_position = from_python(delay.delayed_position)
init_surface = from_python(surface.init_surface)
surface_at = from_python(surface.surface_at)

ROWS = ImprovedLaw().row_tables(DrillString())


def cutting_factors(
    phases, turned, depth, peak, parts=improved.SAWTOOTH_PARTS, resolved=0.0, cutoff=0.0, dt=1e-3
):
    """The improved law's factors, through its kernel function, for a sawtooth peak
    (by default every row's exact step mean: ``chip_cutoff = resolved_chip_steps = 0``)."""
    law = ImprovedLaw(sawtooth_peak=peak, resolved_chip_steps=resolved, chip_cutoff=cutoff)
    lp, rows = law.kernel_parameters(DrillString(), dt)
    return from_python(parts.factors)(lp, rows, phases, turned, depth)


def _chip_by_chip_mean(start, advance):
    """Mean of frac(x) over [start, start + advance], summed one chip at a time.

    Inside chip n the sawtooth is the line x − n, whose integral from a to b is
    ((b − n)² − (a − n)²) / 2; the interval is cut at every integer it crosses.
    """
    end = start + advance
    total, a = 0.0, start
    while a < end:
        n = math.floor(a)
        b = min(end, n + 1.0)
        total += ((b - n) ** 2 - (a - n) ** 2) / 2
        a = b
    return total / advance


@pytest.mark.parametrize(
    ("turned", "depth"),
    [(0.02, 2e-4), (1e-4, 2e-4), (3e-3, 5e-5), (0.05, 1e-3)],  # many chips to a fraction of one
)
@pytest.mark.parametrize("peak", [1.0, 2.0])
def test_step_averaged_sawtooth_matches_a_sampled_average(turned, depth, peak):
    rng = np.random.default_rng(7)
    phases = np.zeros((3, ROWS.shape[1]))
    phases[0] = rng.random(ROWS.shape[1])
    torque, weight = cutting_factors(phases, turned, depth, peak)
    advances = turned / depth * ROWS[3]
    means = np.array([_chip_by_chip_mean(p, a) for p, a in zip(phases[0], advances, strict=True)])
    assert np.all(advances > 0)
    assert torque == pytest.approx(peak * np.dot(ROWS[0], means), rel=1e-12)
    assert weight == pytest.approx(peak * np.dot(ROWS[1], means), rel=1e-12)


@pytest.mark.parametrize("resolved", [16.0, 4.0])
def test_rows_whose_chips_take_few_steps_are_blended_into_their_mean(resolved):
    # one step over which the rows advance from 1/60 to about 2 chips: a row with at
    # least `resolved` steps per chip keeps its exact step mean, one with half that
    # many or fewer takes S's mean 1/2, and those between a linear blend in chips/step
    rng = np.random.default_rng(11)
    phases = np.zeros((3, ROWS.shape[1]))
    phases[0] = rng.random(ROWS.shape[1])
    depth = 2e-4
    advances = np.geomspace(1 / 60, 2.0, ROWS.shape[1])
    seen = set()
    for k, chips in enumerate(advances):
        turned = chips * depth / ROWS[3, k]
        weight = np.clip(resolved * turned / depth * ROWS[3] - 1.0, 0.0, 1.0)
        seen |= {"exact" if w == 0 else "mean" if w == 1 else "blend" for w in weight}
        exact = np.array(
            [
                _chip_by_chip_mean(p, turned / depth * r)
                for p, r in zip(phases[0], ROWS[3], strict=True)
            ]
        )
        means = exact + weight * (0.5 - exact)
        torque, weight_factor = cutting_factors(phases, turned, depth, 1.0, resolved=resolved)
        assert torque == pytest.approx(np.dot(ROWS[0], means), rel=1e-12)
        assert weight_factor == pytest.approx(np.dot(ROWS[1], means), rel=1e-12)
    assert seen == {"exact", "blend", "mean"}


@pytest.mark.parametrize("dt", [2e-3, 1e-3, 2.5e-4, 3.125e-5])
def test_rows_breaking_chips_faster_than_the_cutoff_act_by_their_mean_at_any_step(dt):
    # the bit turns at 10 rad/s, so that the rows break chips at 10 / (Δα_k / d) per
    # second; a row's weight toward S's mean is clamp(f / f_c − 1, 0, 1) for its chip
    # rate f and the cutoff f_c, the same at every step (as long as the step's own guard,
    # resolved_chip_steps, is weaker): the model does not change as the step shrinks
    rng = np.random.default_rng(5)
    phases = np.zeros((3, ROWS.shape[1]))
    phases[0] = rng.random(ROWS.shape[1])
    speed, depth = 10.0, 2e-4
    rates = speed / depth * ROWS[3]  # chips per second, row by row
    cutoff = float(np.sqrt(rates[0] * rates[-1]))  # rows on both sides of it
    weight = np.clip(rates / cutoff - 1.0, 0.0, 1.0)
    assert weight.min() == 0.0 and weight.max() == 1.0
    turned = speed * dt
    exact = np.array([_chip_by_chip_mean(p, a) for p, a in zip(phases[0], rates * dt, strict=True)])
    means = exact + weight * (0.5 - exact)
    torque, weight_factor = cutting_factors(phases, turned, depth, 1.0, cutoff=cutoff, dt=dt)
    assert torque == pytest.approx(np.dot(ROWS[0], means), rel=1e-12)
    assert weight_factor == pytest.approx(np.dot(ROWS[1], means), rel=1e-12)


def test_a_step_that_does_not_turn_forward_takes_the_sawtooth_at_its_start():
    phases = np.zeros((3, ROWS.shape[1]))
    phases[0] = np.linspace(0.1, 0.9, ROWS.shape[1])
    for turned, depth in [(-0.01, 2e-4), (0.0, 2e-4), (0.01, -1e-5)]:
        torque, weight = cutting_factors(phases, turned, depth, 1.0)
        assert torque == pytest.approx(np.dot(ROWS[0], phases[0]), rel=1e-14)
        assert weight == pytest.approx(np.dot(ROWS[1], phases[0]), rel=1e-14)
    lp = original.law_parameters(DrillString())
    assert from_python(original.factors)(lp, ROWS, phases, 0.01, 2e-4) == (1.0, 1.0)


MEANS = [(1.0, improved.SAWTOOTH_PARTS, 0.5), (2.0, improved.SAWTOOTH_PARTS, 0.5),
         (1.0, improved.UNITY_PARTS, 1.0)]  # fmt: skip


@pytest.mark.parametrize(("peak", "parts", "mean"), MEANS)
def test_rows_that_all_take_their_mean_give_the_peak_times_the_mean_exactly(peak, parts, mean):
    # the slowest row advances A chips; from R A = 2 on every row's weight toward S's
    # mean is one, and the factors are peak × mean to the last bit (the sum over the
    # rows would give it to a few ulp); below, the rows' sum, which tends to it
    rng = np.random.default_rng(13)
    resolved, depth = 16.0, 2e-4
    threshold = 2.0 / resolved * depth / ROWS[6, 0]  # the angle at which R A = 2
    for turned in threshold * np.concatenate([[1.0], 1.0 + rng.random(50) * 20.0]):
        phases = np.zeros((3, ROWS.shape[1]))
        phases[0] = rng.random(ROWS.shape[1])
        assert cutting_factors(phases, turned, depth, peak, parts, resolved) == (
            peak * mean, peak * mean)  # fmt: skip
    below = threshold * (1.0 - 1e-6)
    phases[0] = rng.random(ROWS.shape[1])
    torque, weight = cutting_factors(phases, below, depth, peak, parts, resolved)
    assert torque == pytest.approx(peak * mean, rel=1e-6)
    assert weight == pytest.approx(peak * mean, rel=1e-6)
    if parts is improved.SAWTOOTH_PARTS:  # the slowest row's blend still holds its chips
        assert torque != peak * mean


@pytest.mark.parametrize(("turned", "depth"), [(0.02, 2e-4), (3e-3, 5e-5), (-0.01, 2e-4)])
def test_a_unit_sawtooth_goes_through_the_rows_and_gives_one(turned, depth):
    rng = np.random.default_rng(3)
    phases = np.zeros((3, ROWS.shape[1]))
    phases[0] = rng.random(ROWS.shape[1])
    torque, weight = cutting_factors(phases, turned, depth, 1.0, improved.UNITY_PARTS)
    assert torque == pytest.approx(1.0, rel=1e-14) and weight == pytest.approx(1.0, rel=1e-14)
    if turned > 0:  # the rows' integrals were computed (the scratch row holds 2 × advance)
        np.testing.assert_allclose(phases[1], 2 * turned / depth * ROWS[3], rtol=1e-14)


def test_row_weights_sum_to_one_and_phases_advance_by_whole_chips():
    assert ROWS[0].sum() == pytest.approx(1.0, rel=1e-14)
    assert ROWS[1].sum() == pytest.approx(1.0, rel=1e-14)

    class AnnularRows(ImprovedLaw):  # rows that leave the centre of the face uncut
        def row_radii(self, drillstring):
            return np.linspace(0.2, 1.0, self.n_rows + 1) * drillstring.bit_radius

    with pytest.raises(ValueError, match="torque weights sum to 0.96"):
        AnnularRows().row_tables(DrillString())
    assert np.all(ROWS[6] == ROWS[3].min())
    phases = np.zeros((3, ROWS.shape[1]))
    phases[0] = 0.25
    turned, depth = 0.02, 2e-4
    for _ in range(3):  # kept as a pending advance, moved on where they are read
        from_python(improved.advance)(np.zeros(improved.N_LAW_PAR), ROWS, phases, turned, depth)
    assert np.all(phases[0] == 0.25) and phases[2, 0] == pytest.approx(3 * turned / depth)
    from_python(improved.settle)(ROWS, phases)
    expected = np.mod(0.25 + 3 * turned / depth * ROWS[3], 1.0)
    assert np.allclose(phases[0], expected, rtol=0, atol=1e-12)
    assert np.all((phases[0] >= 0) & (phases[0] < 1)) and phases[2, 0] == 0.0


def test_the_rows_factors_read_their_phases_moved_on_by_the_pending_advance():
    # the improved law keeps the steps' advance pending and moves the phases on where
    # ``factors`` reads them (``settle``: in its branch for a step that does not turn
    # forward, and in the rows' loop) or once the advance reaches PENDING_CHIPS: the
    # factors are those of phases advanced row by row at every step, and the phases stay
    # within a chip
    rng = np.random.default_rng(7)
    lp = np.zeros(improved.N_LAW_PAR)
    lp[improved.L_PEAK], lp[improved.L_RESOLVED] = 1.0, 62.5
    start = np.zeros((3, ROWS.shape[1]))
    start[0] = np.linspace(0.1, 0.9, ROWS.shape[1])
    depth = 2e-4
    turns = rng.uniform(0.5, 1.5, 400) * 0.01  # steps of varying length, as in a run
    assert np.sum(turns) / depth * ROWS[6, 0] > 2 * improved.PENDING_CHIPS
    # (angle turned, depth) of the step whose factors read the phases: no forward turn
    # (the factors are S at the phases), and a slow one (no row acts by its mean)
    for turned, read_depth in [(0.0, depth), (-1e-6, depth), (1e-4, depth)]:
        lazy, eager = start.copy(), start.copy()
        settled = 0
        for turn in turns:
            from_python(improved.advance)(lp, ROWS, lazy, turn, depth)
            settled += lazy[2, 0] == 0.0
            x = eager[0] + turn / depth * ROWS[3]
            eager[0] = x - np.floor(x)
        assert settled >= 2 and lazy[2, 0] > 0.0  # moved on by the bound, and now pending
        lazy_factors = from_python(improved.SAWTOOTH_PARTS.factors)(
            lp, ROWS, lazy, turned, read_depth
        )
        eager_factors = from_python(improved.SAWTOOTH_PARTS.factors)(
            lp, ROWS, eager, turned, read_depth
        )
        assert lazy[2, 0] == 0.0  # the factors moved the phases on before reading them
        gap = np.abs(lazy[0] - eager[0])
        np.testing.assert_array_less(np.minimum(gap, 1.0 - gap), 1e-11)  # phases mod 1
        np.testing.assert_allclose(lazy_factors, eager_factors, rtol=1e-9)


def _history(n=400, dt=1e-3):
    """A smooth history with the bit turning forward: Φ = Ω t + b sin, U = V t + c cos."""
    t = np.arange(n) * dt
    omega, v = 20.0, 6e-4
    ang = omega * t + 0.3 * np.sin(7.0 * t)
    spd = omega + 2.1 * np.cos(7.0 * t)
    pos = v * t + 1e-4 * np.cos(5.0 * t)
    vel = v - 5e-4 * np.sin(5.0 * t)
    return pos, vel, ang, spd, dt, omega, v


def _look_up(target, history, j_start=300):
    pos, vel, ang, spd, dt, omega, v = history
    i = len(ang) - 1
    # the candidate closes the history one step after the last stored one
    cand = (ang[i] + dt * spd[i], spd[i], pos[i] + dt * vel[i], vel[i])
    return delayed_position(
        target, i, *cand, dt, j_start, ang, spd, pos, vel, dt, omega, 0.0, v
    )  # fmt: skip


@pytest.mark.parametrize("target", [3.1, 5.0, 6.2])
def test_delayed_look_up_moves_with_the_target_as_its_derivatives_say(target):
    history = _history()
    u, j, theta, du, dtheta, linear = _look_up(target, history)
    assert linear and 0 <= j < len(history[0]) - 1
    delta = 1e-6
    up = _look_up(target + delta, history)
    down = _look_up(target - delta, history)
    assert (up[0] - down[0]) / (2 * delta) == pytest.approx(du, rel=1e-6)
    if up[1] == down[1] == j:  # θ is measured within one interval
        assert (up[2] - down[2]) / (2 * delta) == pytest.approx(dtheta, rel=1e-6)
    # the first-order move is exact to second order in the shift
    shift = 1e-7
    moved = _look_up(target + shift, history)[0]
    assert abs(u + du * shift - moved) < 1e-3 * abs(du * shift)


def test_look_up_inside_the_current_step_is_not_linearised():
    history = _history()
    ang = history[2]
    target = ang[-1] + 0.5 * history[4] * history[3][-1]  # between step i and the candidate
    *_, linear = _look_up(target, history, j_start=len(ang) - 1)
    assert not linear


def test_surface_is_a_line_between_nodes_with_the_slope_it_returns():
    m, sector = 400, 2 * math.pi / 4
    spacing, per_rad = sector / m, m / sector
    surface = np.empty(m)
    lower_node, lower_old = init_surface(surface, spacing, per_rad, 0.3, 20.0, 6e-4)
    surface += 1e-5 * np.sin(np.arange(m))  # a rough surface: slopes differ node to node
    for angle in (0.1234, 0.7, 1.3):
        s, slope, node = surface_at(angle, surface, per_rad, lower_node, lower_old)
        assert node == math.floor(angle * per_rad)
        inside = (node + 0.9) / per_rad - angle  # a shift that stays on the same piece
        moved, _, same = surface_at(angle + inside, surface, per_rad, lower_node, lower_old)
        assert same == node
        assert moved == pytest.approx(s + slope * inside, rel=1e-12, abs=1e-18)


def _depth_case(formulation):
    """A formulation's depth of cut on ``_history`` and a rough surface: (depth_of(u1, phi1)
    one step after the last stored step, par, the candidate (u1, phi1) there)."""
    pos, vel, ang, spd, dt, omega, v = _history()
    m, blades = 400, 4
    sector = 2 * math.pi / blades
    par = np.zeros(layout.N_PAR)
    par[layout.P_BLADES], par[layout.P_DT], par[layout.P_OMEGA0], par[layout.P_V0] = (
        blades,
        dt,
        omega,
        v,
    )
    par[layout.P_NODE_SPACING], par[layout.P_NODES_PER_RAD] = sector / m, m / sector
    surf = np.empty(m)
    nodes = init_surface(surf, sector / m, m / sector, 0.0, omega, v)
    surf -= 1e-5 * np.cos(np.arange(m))  # a rough surface: slopes differ node to node
    i = len(ang) - 1

    def depth_of(u1, phi1):
        """The formulation's depth of cut at a candidate (u1, phi1) one step after step i."""
        return from_python(formulation.depth)(
            par, pos, vel, ang, spd, surf, i, (i + 1) * dt, u1, vel[i], phi1, spd[i], dt,
            i - 80, *nodes,
        )  # fmt: skip

    return depth_of, par, (pos[i] + dt * vel[i], ang[i] + dt * spd[i] + 1e-6)


@pytest.mark.parametrize("formulation", [delay, surface])
def test_the_kernels_depth_of_cut_moves_with_the_angle_as_its_derivatives_say(formulation):
    depth_of, par, (u1, phi1) = _depth_case(formulation)
    blades = par[layout.P_BLADES]
    d, j, lag, dd, dlag, key = depth_of(u1, phi1)
    assert dd != 0.0
    for shift, du in [(1e-8, 0.0), (-3e-8, 2e-10)]:
        assert from_python(formulation.same_piece)(par, phi1 + shift, key)
        exact = depth_of(u1 + du, phi1 + shift)
        moved = d + blades * du + dd * shift
        assert abs(moved - exact[0]) <= 1e-4 * abs(dd * shift), (moved, exact[0])
        assert lag + dlag * shift == pytest.approx(
            exact[2], rel=1e-12, abs=1e-3 * abs(dlag * shift)
        )
    if formulation is surface:  # another pair of nodes: the move is refused
        step_over = (math.floor(phi1 * par[layout.P_NODES_PER_RAD]) + 1.5) / par[
            layout.P_NODES_PER_RAD
        ]
        assert not from_python(formulation.same_piece)(par, step_over, key)


@pytest.mark.parametrize("formulation", [delay, surface])
def test_a_formulation_calls_its_moves_exact_only_where_they_are(formulation):
    # EXACT_MOVE lets the implicit step move a look-up along its derivative by any
    # amount within its piece (linear_acceleration.py). The surface is a line between
    # two nodes, so a move across most of a node spacing gives the look-up there to
    # rounding; the delay's interpolants are curved, and the same move errs at second
    # order, far above rounding
    depth_of, par, (u1, phi1) = _depth_case(formulation)
    spacing = par[layout.P_NODE_SPACING]
    start = (math.floor(phi1 / spacing) + 0.05) * spacing  # near a piece's left end
    d, _, _, dd, _, key = depth_of(u1, start)
    shift = 0.9 * spacing
    assert from_python(formulation.same_piece)(par, start + shift, key)
    error = abs(d + dd * shift - depth_of(u1, start + shift)[0])
    exact = error <= 1e-12 * abs(d)
    assert exact == formulation.EXACT_MOVE, (error, d)


def test_a_bit_stopped_inside_a_step_rests_by_the_balance_where_it_stopped():
    # a step whose two passes (flats loaded and unloaded) both contradict their branch
    # ends with the bit stopped at U̇ = 0 (``stops``); whether the flats hold it is
    # decided at the position where it stopped, not at the step's end. Here the two
    # differ across the holding limit W_f by 5 mN (as in a run of the improved model
    # whose bit rotated backward at U̇ = 0): judged at different positions, the contact
    # logic rested the bit on a reversal of zero length and its position became NaN
    from drillsweep.numerics import contacts

    resolve = from_python(contacts.resolve)

    par = np.zeros(layout.N_PAR)
    par[layout.P_KA], par[layout.P_DT], par[layout.P_OMEGA0] = 7e5, 5e-4, 2.0
    cutting, flats = 7275.0, 7776.0
    u0, u1 = 0.0606971022, 0.0606970945  # where the bit stopped (at the start), the end
    par[layout.P_W0] = cutting + flats + par[layout.P_KA] * 0.5 * (u0 + u1)
    limits = (1e4, 1e3, cutting, flats)
    # (t, u0, v0, φ0, Φ̇0, u1, v1, φ1, Φ̇1, d1, stick, rest, stops)
    out = resolve(par, limits, 0.0, u0, 0.0, 1.0, -2.4, u1, 4.9e-5, 1.0, -2.4, 3e-3,
                  False, False, True)  # fmt: skip
    u, v, _, _, stick, rest, changed = out
    axial = par[layout.P_W0] - par[layout.P_KA] * u - cutting
    assert (u, v, stick, changed) == (u0, 0.0, False, True)
    assert rest and 0.0 <= axial <= flats
