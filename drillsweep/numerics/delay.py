"""Depth of cut by the delay: d = n (U(t) − U(t − t_n)), eqs. 4-6 of the paper.

The surface under the blade is the bit's own position one blade sector ago,
U(t − t_n), with t_n from eq. 5, Φ(t) − Φ(t − t_n) = 2π/n, solved on the stored
history. Positions are interpolated by cubic Hermite polynomials built from the stored
positions and velocities, consistent with the second-order integrator. For t < 0 the
history is uniform drilling (eqs. 19-20), evaluated in closed form, so the history never
runs out. With a non-monotone Φ (backward rotation) the search continues from the
previous lag and returns the crossing nearest to it.

The interface of a depth-of-cut formulation (``surface.py`` has the same):
``start(par, surface)`` → (lag index, lower node, lower value); ``depth(...)`` → (d, lag
index, t_n, ∂d/∂Φ, ∂t_n/∂Φ, key); ``same_piece(par, phi, key)``; ``commit(...)`` after an
accepted step. All are numba functions inlined into the kernel. ``EXACT_MOVE`` says
whether a look-up moved along its derivatives to an angle of the same piece is exact.
"""

import math

from .jit import leaf, part
from .layout import P_BLADES, P_DT, P_OMEGA0, P_PHI0, P_V0

NAME = "delay"
# a look-up moved along its derivatives errs at second order in the move (the
# interpolants are curved): the step moves it only a little (``linear_acceleration.py``)
EXACT_MOVE = False


@leaf
def history_value(j, positions, velocities, dt, slope, offset):
    """Position and velocity at step ``j``; analytic uniform drilling for j < 0."""
    if j >= 0:
        return positions[j], velocities[j]
    return offset + slope * j * dt, slope


@leaf
def hermite(p0, v0, p1, v1, h, theta):
    """The cubic Hermite interpolant of values p and rates v at an interval's ends, at
    the fraction ``theta`` of the interval of length h."""
    t2 = theta * theta
    t3 = t2 * theta
    return (
        (2.0 * t3 - 3.0 * t2 + 1.0) * p0
        + (t3 - 2.0 * t2 + theta) * h * v0
        + (-2.0 * t3 + 3.0 * t2) * p1
        + (t3 - t2) * h * v1
    )


@leaf
def _hermite_slope(p0, v0, p1, v1, h, theta):
    t2 = theta * theta
    return (
        (6.0 * t2 - 6.0 * theta) * p0
        + (3.0 * t2 - 4.0 * theta + 1.0) * h * v0
        + (-6.0 * t2 + 6.0 * theta) * p1
        + (3.0 * t2 - 2.0 * theta) * h * v1
    )


@part
def delayed_position(
    target_angle,
    i,
    cand_angle,
    cand_speed,
    cand_pos,
    cand_vel,
    cand_h,
    j_start,
    ang_hist,
    spd_hist,
    pos_hist,
    vel_hist,
    dt,
    omega0,
    phi0,
    v0,
):
    """U at the most recent time the bit angle was ``target_angle``.

    The history holds steps 0..i; the candidate (the state being solved for, a time
    ``cand_h`` after step i) closes it. Returns (U(t − t_n), interval index j, lag
    fraction θ, dU/d(target), dθ/d(target), linear); j = i means the crossing lies
    inside the current step. The two derivatives are those of the interpolants, and
    ``linear`` says whether they describe the look-up for a nearby target: true where
    the bit turns forward through a stored interval (the interpolants are then C¹ in the
    target), false where the crossing depends on the candidate or lies in an interval
    with a stop or a reversal. The kernel uses them to move a look-up to a slightly
    different target without repeating it; callers that do not use them pay nothing
    once the function is inlined.
    """
    j = j_start
    if j > i:
        j = i
    # step back while the left end of the interval is past the target
    while True:
        a_left, _ = history_value(j, ang_hist, spd_hist, dt, omega0, phi0)
        if a_left <= target_angle or j < -10_000_000:
            break
        j -= 1
    # step forward while the right end is still short of the target
    while j < i:
        a_right, _ = history_value(j + 1, ang_hist, spd_hist, dt, omega0, phi0)
        if a_right > target_angle:
            break
        j += 1
    a0, w0 = history_value(j, ang_hist, spd_hist, dt, omega0, phi0)
    u0, uv0 = history_value(j, pos_hist, vel_hist, dt, v0, 0.0)
    if j < -1:
        a1, w1 = history_value(j + 1, ang_hist, spd_hist, dt, omega0, phi0)
        u1, uv1 = history_value(j + 1, pos_hist, vel_hist, dt, v0, 0.0)
        h = dt
    elif j == -1:  # the last interval of the history: the left limits at t = 0
        a1, w1, u1, uv1, h = phi0, omega0, 0.0, v0, dt
    elif j < i:
        a1, w1 = history_value(j + 1, ang_hist, spd_hist, dt, omega0, phi0)
        u1, uv1 = history_value(j + 1, pos_hist, vel_hist, dt, v0, 0.0)
        h = dt
    else:
        a1, w1, u1, uv1, h = cand_angle, cand_speed, cand_pos, cand_vel, cand_h
    span = a1 - a0
    x = (target_angle - a0) / span if span > 0.0 else 0.5
    x = min(max(x, 0.0), 1.0)
    # where the bit turns forward at both ends, the crossing time is the cubic Hermite
    # interpolant of the inverse function t(Φ) (slopes 1/Φ̇): fourth order, no iteration
    floor = 1e-3 * span / h
    if w0 > floor and w1 > floor:
        m0 = span / (h * w0)
        m1 = span / (h * w1)
        theta = hermite(0.0, m0, 1.0, m1, 1.0, x)
        dtheta = _hermite_slope(0.0, m0, 1.0, m1, 1.0, x) / span
        du = _hermite_slope(u0, uv0, u1, uv1, h, theta) * dtheta
        return hermite(u0, uv0, u1, uv1, h, theta), j, theta, du, dtheta, j < i
    # otherwise (a stop or a reversal inside the interval): Newton on Φ's Hermite cubic
    theta = x
    for _ in range(8):
        slope = _hermite_slope(a0, w0, a1, w1, h, theta)
        if slope <= 0.0:
            break
        step = (hermite(a0, w0, a1, w1, h, theta) - target_angle) / slope
        theta = min(max(theta - step, 0.0), 1.0)
        if abs(step) < 1e-10:  # quadratic convergence: the next step would be ~1e-20
            break
    return hermite(u0, uv0, u1, uv1, h, theta), j, theta, 0.0, 0.0, False


@leaf
def start(par, surface):
    """The lag index of uniform drilling, −t_n0/dt; no surface to track."""
    n = par[P_BLADES]
    j_lag = -int(round(2.0 * math.pi / (n * par[P_OMEGA0] * par[P_DT])))
    return j_lag, 0, 0.0


@part
def depth(
    par, pos, vel, ang, spd, surface, i, t1, u1, v1, phi1, w1, h, j_start, lower_node, lower_old
):  # fmt: skip
    """Depth of cut d (total per revolution) at a candidate state, the lag index and t_n.

    Also returns how the look-up moves with the bit angle at a fixed bit position: the
    derivatives ∂d/∂Φ and ∂t_n/∂Φ, and a key that says for which angles they describe
    it exactly to first order (see ``same_piece``). The run's arrays are passed one by
    one: a tuple of them, unpacked in each of the inlined copies, measured 5-30 % slower
    steps.
    """
    n = par[P_BLADES]
    target = phi1 - 2.0 * math.pi / n
    u_back, j, theta, du_back, dtheta, linear = delayed_position(
        target,
        i,
        phi1,
        w1,
        u1,
        v1,
        h,
        j_start,
        ang,
        spd,
        pos,
        vel,
        par[P_DT],
        par[P_OMEGA0],
        par[P_PHI0],
        par[P_V0],
    )
    if j == i:
        crossing = i * par[P_DT] + theta * h
    else:
        crossing = (j + theta) * par[P_DT]
    lag = t1 - crossing
    key = 0.0 if linear else math.nan
    return n * (u1 - u_back), j, lag, -n * du_back, -par[P_DT] * dtheta, key


@leaf
def same_piece(par, phi1, key):
    """Whether the derivatives of a look-up that returned ``key`` move it to ``phi1``.

    They do where the crossing was found on the stored history with the bit turning
    forward, where the interpolants are continuously differentiable in the angle (key 0,
    else NaN).
    """
    return key == 0.0


@part
def commit(par, surface, p0, u0, p1, u1, j_new, lag, j_lag, lower_node, lower_old, max_lag):
    """After an accepted step: the next search starts from its lag; the longest lag."""
    if lag > max_lag:
        max_lag = lag
    return j_new, lower_node, lower_old, max_lag
