"""Depth of cut d = n (U(t) − surface) in the two formulations the kernel offers.

``delay`` (eqs. 4-6 of the paper): the surface under the blade is the bit's own position
one blade sector ago, U(t − t_n), with t_n from eq. 5, Φ(t) − Φ(t − t_n) = 2π/n, solved
on the stored history. Positions are interpolated by cubic Hermite polynomials built
from the stored positions and velocities, consistent with the second-order integrator.
For t < 0 the history is uniform drilling (eqs. 19-20), evaluated in closed form, so
the history never runs out. With a non-monotone Φ (backward rotation) the search
continues from the previous lag and returns the crossing nearest to it.

``surface``: the bottom-hole surface is tracked as a function of bit angle over one
blade sector (all n blades are alike, so one sector describes the whole bottom). Nodes
k = 0..M-1 sit at angles k Δθ modulo the sector; the surface is lowered to the bit's
position only where a blade passes deeper than it already is. The depth of cut is the
bit's position minus the surface at its current angle, which stays correct through
stick (the surface does not move), backward rotation (the blade meets its own cut) and
bit-bounce (the surface remembers the deepest pass, not the last one).

All functions are numba ``njit``: they take scalars and arrays only.
"""

import math

import numpy as np
from numba import njit

NO_NODE = -(2**62)  # lower_node after backward motion: every node holds what the blade sees

# ---- delay formulation -------------------------------------------------------------


@njit(cache=True, inline="always", error_model="numpy")
def history_value(j, positions, velocities, dt, slope, offset):
    """Position and velocity at step ``j``; analytic uniform drilling for j < 0."""
    if j >= 0:
        return positions[j], velocities[j]
    return offset + slope * j * dt, slope


@njit(cache=True, error_model="numpy")
def _hermite(p0, v0, p1, v1, h, theta):
    t2 = theta * theta
    t3 = t2 * theta
    return (
        (2.0 * t3 - 3.0 * t2 + 1.0) * p0
        + (t3 - 2.0 * t2 + theta) * h * v0
        + (-2.0 * t3 + 3.0 * t2) * p1
        + (t3 - t2) * h * v1
    )


@njit(cache=True, error_model="numpy")
def _hermite_slope(p0, v0, p1, v1, h, theta):
    t2 = theta * theta
    return (
        (6.0 * t2 - 6.0 * theta) * p0
        + (3.0 * t2 - 4.0 * theta + 1.0) * h * v0
        + (-6.0 * t2 + 6.0 * theta) * p1
        + (3.0 * t2 - 2.0 * theta) * h * v1
    )


@njit(cache=True, inline="always", error_model="numpy")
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
        theta = _hermite(0.0, m0, 1.0, m1, 1.0, x)
        dtheta = _hermite_slope(0.0, m0, 1.0, m1, 1.0, x) / span
        du = _hermite_slope(u0, uv0, u1, uv1, h, theta) * dtheta
        return _hermite(u0, uv0, u1, uv1, h, theta), j, theta, du, dtheta, j < i
    # otherwise (a stop or a reversal inside the interval): Newton on Φ's Hermite cubic
    theta = x
    for _ in range(8):
        slope = _hermite_slope(a0, w0, a1, w1, h, theta)
        if slope <= 0.0:
            break
        step = (_hermite(a0, w0, a1, w1, h, theta) - target_angle) / slope
        theta = min(max(theta - step, 0.0), 1.0)
        if abs(step) < 1e-10:  # quadratic convergence: the next step would be ~1e-20
            break
    return _hermite(u0, uv0, u1, uv1, h, theta), j, theta, 0.0, 0.0, False


# ---- surface formulation -----------------------------------------------------------


@njit(cache=True, error_model="numpy")
def init_surface(surface, node_spacing, nodes_per_rad, phi0, omega0, v0):
    """Fill the sector with the helix left by uniform drilling up to t = 0.

    Returns (lower_node, lower_old): the node the blade passed last and its value
    one pass earlier, which is what the blade sees between that node and the next.
    """
    m = surface.shape[0]
    sector = m * node_spacing
    k_end = math.floor(phi0 * nodes_per_rad)  # as surface_at finds it
    for k in range(k_end - m + 1, k_end + 1):
        surface[k % m] = v0 * (k * node_spacing - phi0) / omega0
    lower_old = v0 * (k_end * node_spacing - sector - phi0) / omega0
    return k_end, lower_old


@njit(cache=True, inline="always", error_model="numpy")
def _wrap(k, m):
    """k modulo m for an integer-valued float k, as an integer index in [0, m).

    Exact for |k| < 2⁵⁰: floating-point division and rounding, corrected by one
    comparison, in place of a 64-bit integer division, which is slower by a multiple.
    A non-finite or larger k (a diverging candidate state, which the kernel then fails
    with a status) gives node 0, so that no index leaves the array.
    """
    if not abs(k) < 1.0e15:
        return 0
    index = int(k - m * np.floor(k * (1.0 / m)))
    if index >= m:
        index -= m
    elif index < 0:
        index += m
    return index


@njit(cache=True, inline="always", error_model="numpy")
def surface_at(angle, surface, nodes_per_rad, lower_node, lower_old):
    """Surface depth seen by the blade at ``angle`` (linear between nodes).

    ``nodes_per_rad`` is 1 / node spacing (a multiplication here, not a division).
    Returns (surface, its slope in the angle, the node k to the left as a float): the
    surface is exactly that line for angles whose node is k.
    """
    m = surface.shape[0]
    x = angle * nodes_per_rad
    k = np.floor(x)
    w = x - k
    idx = _wrap(k, m)
    right_idx = idx + 1 if idx + 1 < m else 0
    left = lower_old if k == lower_node else surface[idx]
    right = surface[right_idx]
    return (1.0 - w) * left + w * right, (right - left) * nodes_per_rad, k


@njit(cache=True, inline="always", error_model="numpy")
def cut_surface(
    a_old, u_old, a_new, u_new, surface, node_spacing, nodes_per_rad, lower_node, lower_old
):
    """Lower the surface where the blade passed from (a_old, u_old) to (a_new, u_new).

    Node indices are found as in ``surface_at`` (angle × nodes_per_rad). Returns the
    updated (lower_node, lower_old).
    """
    m = surface.shape[0]
    k_old = math.floor(a_old * nodes_per_rad)
    k_new = math.floor(a_new * nodes_per_rad)
    if k_new == k_old:
        return lower_node, lower_old
    slope = (u_new - u_old) / (a_new - a_old)  # dU/dΦ along the step
    # nodes crossed: k_old+1 .. k_new forward, k_new+1 .. k_old backward; the node index
    # is wrapped once and then stepped, instead of one integer division per node
    first = k_old + 1 if k_new > k_old else k_new + 1
    last = k_new if k_new > k_old else k_old
    idx = _wrap(float(first), m)
    for k in range(first, last + 1):
        if k == k_new and k_new > k_old:
            lower_old = surface[idx]
            lower_node = k
        u = u_old + slope * (k * node_spacing - a_old)
        if u > surface[idx]:
            surface[idx] = u
        idx = idx + 1 if idx + 1 < m else 0
    if k_new < k_old:
        lower_node = NO_NODE
    return lower_node, lower_old
