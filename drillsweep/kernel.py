"""The jitted time-stepping kernel for eqs. 7-8 with a state-dependent delay.

Layout follows the usual split of a compiled core: ``_simulate`` takes only scalars and
arrays the caller allocated, writes into them and returns a status code; validation,
configuration and I/O live in ``solver.py``. Parameters travel in the float array
``par`` and the integer array ``opt``, indexed by the constants below.

The kernel and its helpers are compiled without numba's reference-counted runtime
(``_nrt=False``, a flag of numba's ``jit`` that is not part of its documented API): the
kernel allocates nothing, and with the runtime on, every array handed to a helper in
the step loop costs atomic reference-count updates, which took more than half of the
step time (``benchmarks/kernel_floor.py`` measures the step against a floor loop
compiled the same way). The helpers that take arrays are inlined into the loop, and
divisions by constants are multiplications by reciprocals computed once, because a
step is one chain of dependent operations. The kernel also lets the compiler fuse a
multiplication and an addition into one instruction with a single rounding
(``fastmath={"contract"}``, LLVM's ``contract`` flag, and none of the other fast-math
licences: no reassociation, no assumptions about NaN or infinity). That changes results
by rounding only, and took 10-15 % off the improved law's step, whose sawtooth average
is mostly multiply-adds; the original law's step measured up to 10 % slower with it,
and stays well within its target.

Integrators (both fixed-step):

* ``linear_acceleration`` (the paper's method; Newmark β = 1/6, γ = 1/2, second order):
  x₁ = x₀ + h v₀ + h² (a₀/3 + a₁/6), v₁ = v₀ + h (a₀ + a₁)/2, with a₁ the acceleration
  at the end of the step. The bit-rock force depends on x₁, v₁ and the delayed history,
  so a₁ is found by fixed-point iteration to a tolerance (contraction ≈ h² k/(6m)), which
  keeps the order of the method in smooth phases.
* ``rk4``: classical Runge-Kutta on (U, U̇, Φ, Φ̇), a second, independent method for
  verification.

Non-smooth events (see docs/model.md for the reading of the paper):

* Torsional stick is a mode, not a chattering sign function: when Φ̇ changes sign in
  contact and the driving torque K_t (Ω0 t − Φ) lies within the resisting torque
  [−T_f, T_c + T_f], the bit stops (Φ̇ = 0) and stays until the driving torque leaves
  that interval; otherwise it rotates backward, resisted by friction.
* Axial rest: when U̇ changes sign in contact the wear-flat force W_f H(U̇) takes the
  value in [0, W_f] that holds the bit; the bit stays until the net force leaves that
  interval. While the bit is torsionally stuck it cannot penetrate (any downward force
  is carried by the rock); it may lift off.
* Bit-bounce: for d <= 0 the cutting and friction forces vanish.

Events are resolved at step ends (a velocity that crosses zero inside a step is set to
zero at the interpolated crossing position), which is first order at the event and
leaves the order of the integrator in smooth phases intact.
"""

import math

import numpy as np
from numba import njit

from .bitrock import LAW_SAWTOOTH, advance_sawtooth, cutting_factors
from .depth_of_cut import cut_surface, delayed_position, init_surface, surface_at

CONTRACT = {"contract"}  # the one fast-math flag the kernel uses (see the module docstring)

# ---- float parameters ----------------------------------------------------------------
P_MASS, P_INERTIA, P_CA, P_CT, P_KA, P_KT = 0, 1, 2, 3, 4, 5
P_W0, P_WF, P_TF, P_KW, P_KTC = 6, 7, 8, 9, 10
P_V0, P_OMEGA0, P_PHI0, P_BLADES, P_DT, P_KICK = 11, 12, 13, 14, 15, 16
P_SAW_PEAK, P_NODE_SPACING, P_EARLY_TOL, P_ITER_TOL, P_AXIAL_KICK = 17, 18, 19, 20, 21
P_INV_MASS, P_INV_INERTIA, P_NODES_PER_RAD = 22, 23, 24  # 1/M, 1/I, 1/node spacing
N_PAR = 25

# ---- integer options -------------------------------------------------------------------
O_STEPS, O_LAW, O_INTEGRATOR, O_DEPTH, O_WINDOW, O_EARLY, O_MAX_ITER, O_CHECK = range(8)
N_OPT = 8
LINEAR_ACCELERATION, RK4 = 0, 1
DEPTH_DELAY, DEPTH_SURFACE = 0, 1

# ---- status codes ----------------------------------------------------------------------
OK = 0
NONFINITE = 1  # the state became NaN or infinite
OUT_OF_RANGE = 2  # the state left the kernel's valid range (|Φ̇| > 1000 Ω0, say)
DELAY_NOT_FOUND = 3  # eq. 5 has no solution on the history (runaway backward rotation)
STATUS_NAMES = ("ok", "nonfinite", "out_of_range", "delay_not_found")

# early stop: this many check intervals in a row with a falling deviation, the last one
# below the early-stop tolerance; the statistics then cover those intervals
EARLY_STOP_BLOCKS = 3
QN_CONTRACTION = 1e-3  # bound on the contraction of the implicit step's quasi-Newton iteration

# ---- per-step flags ----------------------------------------------------------------------
F_STICK, F_REST, F_LOOSE = 1, 2, 4

# ---- metrics over the evaluation window --------------------------------------------------
(
    M_STEPS,
    M_TIME,
    M_SPEED_MIN,
    M_SPEED_MAX,
    M_SPEED_MEAN,
    M_VEL_MIN,
    M_VEL_MAX,
    M_VEL_MEAN,
    M_DEPTH_MIN,
    M_DEPTH_MAX,
    M_DEPTH_MEAN,
    M_STICK_FRACTION,
    M_REST_FRACTION,
    M_LOOSE_FRACTION,
    M_STICK_EVENTS,
    M_BOUNCE_EVENTS,
    M_DEVIATION_FIRST,
    M_DEVIATION_SECOND,
    M_PENETRATION_RATE,
    M_EARLY_STOP,
    M_BACKWARD_FRACTION,
    M_MAX_LAG,
    M_EVALUATIONS,
    M_WINDOW,
) = range(24)
N_METRICS = 24


@njit(cache=True, inline="always", error_model="numpy")
def _branches(d, v, w, stick, rest):
    """Which bit-rock terms act, from the Heaviside and sign factors of eqs. 7-8.

    Returns (cutting torque on, friction torque sign, cutting weight on, friction
    weight on) as floats. Within one step the kernel evaluates them once, at the
    predicted end of the step, and keeps them for the corrections, so that the
    fixed-point iteration solves a smooth problem; a switch inside the step is then
    resolved by the event logic at its end.
    """
    cut_t = 0.0
    fric_t = 0.0
    cut_w = 0.0
    fric_w = 0.0
    if d > 0.0:
        if not stick and w >= 0.0:
            cut_t = 1.0
        if not stick and (v >= 0.0 or rest):
            fric_t = 1.0 if w > 0.0 else (-1.0 if w < 0.0 else 0.0)
        if not rest and (w >= 0.0 or stick):
            cut_w = 1.0
        if not rest and v >= 0.0:
            fric_w = 1.0
    return cut_t, fric_t, cut_w, fric_w


@njit(cache=True, inline="always", error_model="numpy")
def _accelerations(par, t, u, v, phi, w, d, f_torque, f_weight, stick, rest, branches):
    """Accelerations (Ü, Φ̈) from eqs. 7-8 with the given contact modes and branches.

    Divides by the inertias through their reciprocals, stored in ``par``: a step is one
    long chain of dependent operations, and a division's latency is several
    multiplications'.
    """
    cut_t, fric_t, cut_w, fric_w = branches
    a_phi = 0.0
    if not stick:
        torque = -par[P_CT] * w - par[P_KT] * (phi - par[P_OMEGA0] * t)
        torque -= cut_t * par[P_KTC] * d * f_torque + fric_t * par[P_TF]
        a_phi = torque * par[P_INV_INERTIA]
    a_u = 0.0
    if not rest:
        force = par[P_W0] - par[P_CA] * v - par[P_KA] * (u - par[P_V0] * t)
        force -= cut_w * par[P_KW] * d * f_weight + fric_w * par[P_WF]
        a_u = force * par[P_INV_MASS]
    return a_u, a_phi


@njit(cache=True, inline="always", error_model="numpy")
def _depth(
    opt, par, pos, vel, ang, spd, surface, i, t1, u1, v1, phi1, w1, h, j_start, lower_node,
    lower_old,
):  # fmt: skip
    """Depth of cut d (total per revolution) at a candidate state, the lag index and t_n.

    Also returns how the look-up moves with the bit angle at a fixed bit position: the
    derivatives ∂d/∂Φ and ∂t_n/∂Φ, and a key that says for which angles they describe
    it exactly to first order (see ``_same_piece``). The run's arrays are passed one by
    one: a tuple of them, unpacked in each of the inlined copies, measured 5-30 % slower
    steps.
    """
    n = par[P_BLADES]
    if opt[O_DEPTH] == DEPTH_SURFACE:
        s, slope, node = surface_at(phi1, surface, par[P_NODES_PER_RAD], lower_node, lower_old)
        return n * (u1 - s), j_start, 0.0, -n * slope, 0.0, node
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


@njit(cache=True, inline="always", error_model="numpy")
def _end_state(u_base, v_base, p0, p_turn, w_base, a_u1, a_phi1, sixth_dt2, half_dt):
    """(U, U̇, Φ, Φ̇) at the end of a linear-acceleration step with end accelerations a₁.

    x₁ = [x₀ + h v₀ + h² a₀/3] + (h²/6) a₁ and v₁ = [v₀ + h a₀/2] + (h/2) a₁, the brackets
    computed once per step (``u_base``, ``v_base``, ``w_base``; for the angle, the turn
    ``p_turn`` = h Φ̇₀ + h² Φ̈₀/3, added to Φ₀ last, so that the turn keeps its digits).
    """
    u1 = u_base + sixth_dt2 * a_u1
    v1 = v_base + half_dt * a_u1
    p1 = p0 + (p_turn + sixth_dt2 * a_phi1)
    w1 = w_base + half_dt * a_phi1
    return u1, v1, p1, w1


@njit(cache=True, inline="always", error_model="numpy")
def _same_piece(opt, par, phi1, key):
    """Whether the look-up that returned ``key`` is, at angle ``phi1``, on the same smooth
    piece, so that its derivatives move it there to first order.

    Surface: the same pair of nodes (the surface is a line between them). Delay: the
    crossing was found on the stored history with the bit turning forward, where the
    interpolants are continuously differentiable in the angle (key 0, else NaN).
    """
    if opt[O_DEPTH] == DEPTH_SURFACE:
        return np.floor(phi1 * par[P_NODES_PER_RAD]) == key
    return key == 0.0


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _rk4_stage(ctx, args, t, u, v, phi, w, h):
    """Derivatives (U̇, Ü, Φ̇, Φ̈) at one RK4 stage, a time ``h`` after step i."""
    par = ctx[1]
    law, rows, progress, peak, i, phi_start, d_start, j_lag, lower_node, lower_old, stick, rest = (
        args
    )
    if h == 0.0:
        d = d_start
    else:
        opt, par, pos, vel, ang, spd, surface = ctx
        d, _, _, _, _, _ = _depth(
            opt, par, pos, vel, ang, spd, surface, i, t, u, v, phi, w, h, j_lag, lower_node,
            lower_old,
        )  # fmt: skip
    f_t, f_w = cutting_factors(law, rows, progress, phi - phi_start, d_start, peak)
    branches = _branches(d, v, w, stick, rest)
    a_u, a_phi = _accelerations(par, t, u, v, phi, w, d, f_t, f_w, stick, rest, branches)
    return (0.0 if rest else v), a_u, (0.0 if stick else w), a_phi


@njit(cache=True, inline="always", error_model="numpy")
def _static_balance(par, t, u, phi, d, f_torque, f_weight, stick, v):
    """Driving torque and axial force on a bit at rest, and what the rock can resist.

    Returns (driving torque, forward and backward torque capacity, axial force without
    the wear-flat term, axial force limit below which the flats hold the bit).
    """
    contact = d > 0.0
    drive = -par[P_KT] * (phi - par[P_OMEGA0] * t)
    cap_fwd = 0.0
    cap_bwd = 0.0
    if contact:
        cap_fwd = par[P_KTC] * d * f_torque + par[P_TF]
        cap_bwd = par[P_TF]
    axial = par[P_W0] - par[P_CA] * v - par[P_KA] * (u - par[P_V0] * t)
    if contact and not stick:
        axial -= par[P_KW] * d * f_weight
    return drive, cap_fwd, cap_bwd, axial


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _simulate(par, opt, rows, progress, pos, vel, ang, spd, dep, flags, surface, metrics):
    """Integrate from the kicked uniform-drilling history; write histories and metrics.

    Arrays (float64 unless stated): ``rows`` (7, K) cutter-row table, ``progress`` (2, K)
    sawtooth phases, ``pos``/``vel``/``ang``/``spd``/``dep`` (n_steps+1,) U, U̇, Φ, Φ̇, d,
    ``flags`` int8 (n_steps+1,), ``surface`` (M,), ``metrics`` (N_METRICS,).
    Returns a status code.
    """
    dt = par[P_DT]
    n_steps = opt[O_STEPS]
    law = opt[O_LAW]
    implicit = opt[O_INTEGRATOR] == LINEAR_ACCELERATION
    tracks_surface = opt[O_DEPTH] == DEPTH_SURFACE
    max_iterations = opt[O_MAX_ITER]
    early_stop = opt[O_EARLY] != 0
    omega0 = par[P_OMEGA0]
    v0 = par[P_V0]
    n = par[P_BLADES]
    d0 = 2.0 * math.pi * v0 / omega0
    peak = par[P_SAW_PEAK]
    tol = par[P_ITER_TOL]
    half_dt_ca = 0.5 * dt * par[P_CA] / par[P_MASS]
    sixth_dt2 = dt * dt / 6.0
    third_dt2 = dt * dt / 3.0
    half_dt = 0.5 * dt
    # reciprocals of the quasi-Newton derivatives (axial: without and with the cutting
    # stiffness) and of the scales of the convergence test and the early-stop deviation
    inv_jacobian_phi = 1.0 / (
        1.0 + 0.5 * dt * par[P_CT] / par[P_INERTIA] + sixth_dt2 * par[P_KT] / par[P_INERTIA]
    )
    inv_jacobian_u_free = 1.0 / (1.0 + half_dt_ca + sixth_dt2 * par[P_KA] / par[P_MASS])
    inv_jacobian_u_cut = 1.0 / (
        1.0 + half_dt_ca + sixth_dt2 * (par[P_KA] + n * par[P_KW]) / par[P_MASS]
    )
    converged_u = QN_CONTRACTION * dt / (v0 * tol)
    converged_phi = QN_CONTRACTION * dt / (omega0 * tol)
    inv_omega0 = 1.0 / omega0
    inv_d0 = 1.0 / d0
    cut_scale_phi = par[P_KTC] * par[P_INV_INERTIA]
    cut_scale_u = par[P_KW] * par[P_INV_MASS]
    u_range = 100.0 * par[P_W0] / par[P_KA] + 1000.0 * d0  # valid |U - V0 t| [m]
    lower_node, lower_old = init_surface(
        surface, par[P_NODE_SPACING], par[P_NODES_PER_RAD], par[P_PHI0], omega0, v0
    )
    for k in range(progress.shape[1]):
        progress[0, k] = 0.0

    # eqs. 21-22: U(0+) = 0, U̇(0+) = V0 (times axial_kick), Φ(0+) = Φ0, Φ̇(0+) = kick Ω0
    pos[0] = 0.0
    vel[0] = par[P_AXIAL_KICK] * v0
    ang[0] = par[P_PHI0]
    spd[0] = par[P_KICK] * omega0
    stick = False
    rest = False
    ctx = (opt, par, pos, vel, ang, spd, surface)
    j_lag = -int(round(2.0 * math.pi / (n * omega0 * dt)))
    d_now, j_lag, lag, _, _, _ = _depth(
        opt, par, pos, vel, ang, spd, surface, 0, 0.0, pos[0], vel[0], ang[0], spd[0], dt,
        j_lag, lower_node, lower_old,
    )  # fmt: skip
    dep[0] = d_now
    flags[0] = 0
    f_t, f_w = cutting_factors(law, rows, progress, 0.0, d_now, peak)
    branches = _branches(d_now, vel[0], spd[0], False, False)
    a_u, a_phi = _accelerations(
        par, 0.0, pos[0], vel[0], ang[0], spd[0], d_now, f_t, f_w, False, False, branches
    )

    status = OK
    n_end = n_steps
    check = opt[O_CHECK]
    to_check = check  # steps to the next early-stop test
    previous_block = 1e300
    block_max = 0.0
    events = 0
    max_lag = 0.0
    evaluations = 0
    decaying_blocks = 0
    window = opt[O_WINDOW]
    cut_phi = branches[0] * cut_scale_phi
    cut_u = branches[2] * cut_scale_u
    s_u, s_phi = a_u + cut_u * d_now * f_w, a_phi + cut_phi * d_now * f_t
    s_u_prev, s_phi_prev, s_u_prev2, s_phi_prev2 = s_u, s_phi, s_u, s_phi
    smooth_predictor = False
    history_steps = 0  # steps since the last mode switch
    p1_a, u1_a, d_a, j_a, lag_a, dd_a, dlag_a, key_a = 0.0, 0.0, 0.0, 0, 0.0, 0.0, 0.0, math.nan
    # the improved law's look-up is moved by its derivative only where the move is within
    # the iteration tolerance (relative to the stationary depth of cut): its error, of
    # second order in a move that small, is then far below what the iteration accepts,
    # which its convergence test could not see; a larger move repeats the look-up
    move_limit = tol * d0
    for i in range(n_steps):
        t1 = (i + 1) * dt
        u0_, v0_, p0_, w0_ = pos[i], vel[i], ang[i], spd[i]
        if implicit:
            # the parts of the end state that the end accelerations do not change, so that
            # each candidate state costs one multiplication and addition per variable
            # (the step is one chain of dependent operations: no divisions on it)
            u_base = u0_ + dt * v0_ + third_dt2 * a_u
            v_base = v0_ + half_dt * a_u
            p_turn = dt * w0_ + third_dt2 * a_phi
            w_base = w0_ + half_dt * a_phi
            # predictor. The accelerations are split into the cutting term c d f, where
            # f is the step-averaged sawtooth (noisy from step to step), and the rest:
            # the rest and d are extrapolated from the last three steps (unless a mode
            # switched), f is taken at the predicted end of the step. The corrections
            # move that end by O(h³) rad, far below a chip angle, so f is kept for them.
            if smooth_predictor:
                su1 = 3.0 * (s_u - s_u_prev) + s_u_prev2
                sp1 = 3.0 * (s_phi - s_phi_prev) + s_phi_prev2
                d_pred = 3.0 * (dep[i] - dep[i - 1]) + dep[i - 2]
            else:
                su1, sp1, d_pred = s_u, s_phi, dep[i]
            ap1 = sp1 - cut_phi * d_pred * f_t
            au1 = su1 - cut_u * d_pred * f_w
            if law == LAW_SAWTOOTH:
                # the end of the step predicted with the previous step's sawtooth factors:
                # the new factors are the step-average over the angle turned to it, and the
                # look-up at it does not wait for them, so the processor computes the two
                # side by side; the first evaluation moves the look-up to the angle the new
                # factors give through its derivative (see move_limit)
                turned = p_turn + sixth_dt2 * ap1
                p1_a = p0_ + turned
                u1_a = u_base + sixth_dt2 * au1
                d_a, j_a, lag_a, dd_a, dlag_a, key_a = _depth(
                    opt, par, pos, vel, ang, spd, surface, i, t1, u1_a, v_base + half_dt * au1,
                    p1_a, w_base + half_dt * ap1, dt, j_lag, lower_node, lower_old,
                )  # fmt: skip
                f_t, f_w = cutting_factors(law, rows, progress, turned, dep[i], peak)
                ap1 = sp1 - cut_phi * d_pred * f_t
                au1 = su1 - cut_u * d_pred * f_w
            for iteration in range(max_iterations):
                u1, v1, p1, w1 = _end_state(
                    u_base, v_base, p0_, p_turn, w_base, au1, ap1, sixth_dt2, half_dt
                )
                shift = p1 - p1_a
                if (
                    law == LAW_SAWTOOTH
                    and iteration == 0
                    and abs(dd_a * shift) <= move_limit
                    and _same_piece(opt, par, p1, key_a)
                ):
                    d1 = d_a + n * (u1 - u1_a) + dd_a * shift
                    j_new = j_a
                    lag = lag_a + dlag_a * shift
                else:
                    d1, j_new, lag, _, _, _ = _depth(
                        opt, par, pos, vel, ang, spd, surface, i, t1, u1, v1, p1, w1, dt,
                        j_lag, lower_node, lower_old,
                    )  # fmt: skip
                if iteration == 0:
                    branches = _branches(d1, v1, w1, stick, rest)
                au_new, ap_new = _accelerations(
                    par, t1, u1, v1, p1, w1, d1, f_t, f_w, stick, rest, branches
                )
                evaluations += 1
                # quasi-Newton update: the residual divided by the derivative of the
                # linear (damping, stiffness, cutting-stiffness) part with respect to a₁
                inv_jacobian_u = inv_jacobian_u_cut if branches[2] > 0.0 else inv_jacobian_u_free
                step_u = (au_new - au1) * inv_jacobian_u
                step_phi = (ap_new - ap1) * inv_jacobian_phi
                au1 += step_u
                ap1 += step_phi
                # the error left after the update is the step times the contraction of
                # the quasi-Newton iteration, bounded by QN_CONTRACTION (the couplings it
                # leaves out, through the delayed look-up, are that much weaker); once
                # it is below the tolerance on the end velocities (relative to V0 and
                # Ω0), the state is rebuilt from the updated accelerations and accepted
                if max(abs(step_u) * converged_u, abs(step_phi) * converged_phi) < 1.0:
                    u1, v1, p1, w1 = _end_state(
                        u_base, v_base, p0_, p_turn, w_base, au1, ap1, sixth_dt2, half_dt
                    )
                    au_new, ap_new = au1, ap1
                    break
            # without convergence (a step across a switch) the last evaluated state and
            # its accelerations are kept; the event logic below resolves the switch
            au1, ap1 = au_new, ap_new
        else:  # classical RK4 on (U, U̇, Φ, Φ̇)
            t0 = i * dt
            h = 0.5 * dt
            args = (
                law, rows, progress, peak, i, p0_, dep[i], j_lag, lower_node, lower_old,
                stick, rest,
            )  # fmt: skip
            k1 = _rk4_stage(ctx, args, t0, u0_, v0_, p0_, w0_, 0.0)
            k2 = _rk4_stage(
                ctx, args, t0 + h, u0_ + h * k1[0], v0_ + h * k1[1], p0_ + h * k1[2],
                w0_ + h * k1[3], h,
            )  # fmt: skip
            k3 = _rk4_stage(
                ctx, args, t0 + h, u0_ + h * k2[0], v0_ + h * k2[1], p0_ + h * k2[2],
                w0_ + h * k2[3], h,
            )  # fmt: skip
            k4 = _rk4_stage(
                ctx, args, t1, u0_ + dt * k3[0], v0_ + dt * k3[1], p0_ + dt * k3[2],
                w0_ + dt * k3[3], dt,
            )  # fmt: skip
            sixth = dt / 6.0
            u1 = u0_ + sixth * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
            v1 = v0_ + sixth * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
            p1 = p0_ + sixth * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2])
            w1 = w0_ + sixth * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3])
            if stick:
                p1, w1 = p0_, 0.0
            if rest:
                u1, v1 = u0_, 0.0
            d1, j_new, lag, _, _, _ = _depth(
                opt, par, pos, vel, ang, spd, surface, i, t1, u1, v1, p1, w1, dt, j_lag,
                lower_node, lower_old,
            )  # fmt: skip
            f_t, f_w = cutting_factors(law, rows, progress, p1 - p0_, dep[i], peak)
        changed = False

        # ---- torsional stick: enter at a sign change of Φ̇ in contact, leave on slip
        turns = w0_ != w1 and (w0_ > 0.0 >= w1 or w0_ < 0.0 <= w1)
        if stick or (turns and d1 > 0.0):
            drive, cap_fwd, cap_bwd, axial = _static_balance(
                par, t1, u1, p1, d1, f_t, f_w, stick, v1
            )
        if stick:
            if drive > cap_fwd or drive < -cap_bwd:
                stick = False
                changed = True
        elif turns and d1 > 0.0:
            if -cap_bwd <= drive <= cap_fwd:
                frac = w0_ / (w0_ - w1)
                p1 = p0_ + 0.5 * frac * dt * w0_
                w1 = 0.0
                stick = True
                changed = True
        if stick and v1 > 0.0:  # no penetration without rotation
            v1 = 0.0
            rest = True
            changed = True

        # ---- axial rest on the wear flats (or on the rock while stuck)
        reverses = v0_ != v1 and (v0_ > 0.0 >= v1 or v0_ < 0.0 <= v1)
        if rest or (reverses and d1 > 0.0):
            drive, cap_fwd, cap_bwd, axial = _static_balance(
                par, t1, u1, p1, d1, f_t, f_w, stick, 0.0
            )
        if rest:
            if d1 <= 0.0 or axial < 0.0 or (not stick and axial > par[P_WF]):
                rest = False
                changed = True
        elif reverses and d1 > 0.0:
            if axial >= 0.0 and (stick or axial <= par[P_WF]):
                frac = v0_ / (v0_ - v1)
                u1 = u0_ + 0.5 * frac * dt * v0_
                v1 = 0.0
                rest = True
                changed = True
        if changed or not implicit:
            if changed:
                d1, j_new, lag, _, _, _ = _depth(
                    opt, par, pos, vel, ang, spd, surface, i, t1, u1, v1, p1, w1, dt, j_lag,
                    lower_node, lower_old,
                )  # fmt: skip
                f_t, f_w = cutting_factors(law, rows, progress, p1 - p0_, dep[i], peak)
            branches = _branches(d1, v1, w1, stick, rest)
            a_u, a_phi = _accelerations(
                par, t1, u1, v1, p1, w1, d1, f_t, f_w, stick, rest, branches
            )
        else:
            a_u, a_phi = au1, ap1
        cut_phi = branches[0] * cut_scale_phi
        cut_u = branches[2] * cut_scale_u
        s_u_prev2, s_phi_prev2, s_u_prev, s_phi_prev = s_u_prev, s_phi_prev, s_u, s_phi
        s_u, s_phi = a_u + cut_u * d1 * f_w, a_phi + cut_phi * d1 * f_t
        history_steps = 0 if changed else history_steps + 1
        smooth_predictor = history_steps >= 3

        # ---- validity of the state (the sum is finite only if every term is, or
        # overflows, far outside the range checked next)
        if not math.isfinite(u1 + v1 + p1 + w1 + d1):
            status = NONFINITE
        elif abs(w1) > 1000.0 * omega0 or abs(u1 - v0 * t1) > u_range:
            status = OUT_OF_RANGE
        elif j_new < -10_000_000:
            status = DELAY_NOT_FOUND
        if status != OK:
            n_end = i
            break

        # ---- commit step i+1
        pos[i + 1], vel[i + 1], ang[i + 1], spd[i + 1], dep[i + 1] = u1, v1, p1, w1, d1
        flag = 0
        if stick:
            flag |= F_STICK
        if rest:
            flag |= F_REST
        if d1 <= 0.0:
            flag |= F_LOOSE
        flags[i + 1] = flag
        if flag & (F_STICK | F_LOOSE) and not flags[i] & (F_STICK | F_LOOSE):
            events += 1
        if tracks_surface:
            lower_node, lower_old = cut_surface(
                p0_,
                u0_,
                p1,
                u1,
                surface,
                par[P_NODE_SPACING],
                par[P_NODES_PER_RAD],
                lower_node,
                lower_old,
            )
        else:
            j_lag = j_new
            if lag > max_lag:
                max_lag = lag
        advance_sawtooth(law, rows, progress, p1 - p0_, dep[i])

        # ---- early stop: the perturbation has died out in both motions
        deviation = max(abs(w1 - omega0) * inv_omega0, abs(d1 - d0) * inv_d0)
        if deviation > block_max:
            block_max = deviation
        to_check -= 1
        if to_check == 0:
            to_check = check
            decaying_blocks = decaying_blocks + 1 if block_max < previous_block else 0
            if (
                early_stop
                and events == 0
                and decaying_blocks >= EARLY_STOP_BLOCKS
                and block_max < par[P_EARLY_TOL]
            ):
                n_end = i + 1
                window = EARLY_STOP_BLOCKS * check
                metrics[M_EARLY_STOP] = 1.0
                break
            previous_block = block_max
            block_max = 0.0

    metrics[M_STEPS] = n_end
    metrics[M_WINDOW] = window * dt
    metrics[M_TIME] = n_end * dt
    metrics[M_MAX_LAG] = max_lag
    metrics[M_EVALUATIONS] = evaluations / max(n_end, 1)
    if status == OK:
        _window_statistics(par, window, n_end, pos, vel, spd, dep, flags, d0, metrics)
    return status


@njit(cache=True, error_model="numpy", _nrt=False, fastmath=CONTRACT)
def _window_statistics(par, window, n_end, pos, vel, spd, dep, flags, d0, metrics):
    """Extremes, means, time fractions and event counts over the last ``window`` steps."""
    start = max(0, n_end - window)
    middle = (start + n_end) // 2
    omega0 = par[P_OMEGA0]
    count = n_end - start + 1
    s_min, s_max, s_sum = 1e300, -1e300, 0.0
    v_min, v_max, v_sum = 1e300, -1e300, 0.0
    d_min, d_max, d_sum = 1e300, -1e300, 0.0
    n_stick, n_rest, n_loose, n_back = 0, 0, 0, 0
    stick_events, bounce_events = 0, 0
    dev_first, dev_second = 0.0, 0.0
    for k in range(start, n_end + 1):
        s, v, d, f = spd[k], vel[k], dep[k], flags[k]
        s_min, s_max, s_sum = min(s_min, s), max(s_max, s), s_sum + s
        v_min, v_max, v_sum = min(v_min, v), max(v_max, v), v_sum + v
        d_min, d_max, d_sum = min(d_min, d), max(d_max, d), d_sum + d
        if f & F_STICK:
            n_stick += 1
        if f & F_REST:
            n_rest += 1
        if f & F_LOOSE:
            n_loose += 1
        if s < 0.0:
            n_back += 1
        if k > start:
            if f & F_STICK and not flags[k - 1] & F_STICK:
                stick_events += 1
            if f & F_LOOSE and not flags[k - 1] & F_LOOSE:
                bounce_events += 1
        deviation = max(abs(s - omega0) / omega0, abs(d - d0) / d0)
        if k <= middle:
            dev_first = max(dev_first, deviation)
        else:
            dev_second = max(dev_second, deviation)
    metrics[M_SPEED_MIN], metrics[M_SPEED_MAX], metrics[M_SPEED_MEAN] = s_min, s_max, s_sum / count
    metrics[M_VEL_MIN], metrics[M_VEL_MAX], metrics[M_VEL_MEAN] = v_min, v_max, v_sum / count
    metrics[M_DEPTH_MIN], metrics[M_DEPTH_MAX], metrics[M_DEPTH_MEAN] = d_min, d_max, d_sum / count
    metrics[M_STICK_FRACTION] = n_stick / count
    metrics[M_REST_FRACTION] = n_rest / count
    metrics[M_LOOSE_FRACTION] = n_loose / count
    metrics[M_BACKWARD_FRACTION] = n_back / count
    metrics[M_STICK_EVENTS] = stick_events
    metrics[M_BOUNCE_EVENTS] = bounce_events
    metrics[M_DEVIATION_FIRST] = dev_first
    metrics[M_DEVIATION_SECOND] = dev_second
    span = (n_end - start) * par[P_DT]
    metrics[M_PENETRATION_RATE] = (pos[n_end] - pos[start]) / span if span > 0 else 0.0
