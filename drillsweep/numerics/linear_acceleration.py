"""The linear acceleration method (the paper's; Newmark β = 1/6, γ = 1/2, second order).

    x₁ = x₀ + h v₀ + h² (a₀/3 + a₁/6),   v₁ = v₀ + h (a₀ + a₁)/2

with a₁ the acceleration at the end of the step. The bit-rock force depends on x₁, v₁
and the delayed history, so a₁ is found by a quasi-Newton iteration to a tolerance
(contraction ≈ h² k/(6m)), which keeps the order of the method in smooth phases.

The interface of an integrator (``rk4.py`` has the same): ``make(law, depth)`` returns
a namespace with ``IMPLICIT`` (whether the step returns its end accelerations),
``COARSE`` (whether the kernel may take steps of several dt in smooth phases),
``setup(par, lp)`` (constants of a run), ``setup_step(par, lp, h)`` (the same for steps
of length h), ``within`` (the method's interpolant inside a step), ``restart(cst, mem, d,
branches)`` (the memory for steps of another length from the present state),
``present_accelerations(mem)``, ``start(cst, a_u, a_phi, d, f_t, f_w,
branches)`` (the memory carried from step to step), ``step(...)`` and ``remember(...)``
(the memory after the contact logic settled the step). ``law`` and ``depth`` are the
namespaces of kernel functions of a bit-rock law and a depth-of-cut formulation.
"""

import math
import types

from .jit import FIRST, leaf, part
from .layout import (
    BR_CUT_TORQUE,
    BR_CUT_WEIGHT,
    BR_FRICTION_WEIGHT,
    P_BLADES,
    P_CA,
    P_CT,
    P_DT,
    P_INERTIA,
    P_INV_INERTIA,
    P_INV_MASS,
    P_ITER_TOL,
    P_KA,
    P_KT,
    P_MASS,
    P_OMEGA0,
    P_V0,
)
from .motion import accelerations

NAME = "linear_acceleration"
QN_CONTRACTION = 1e-3  # bound on the contraction of the quasi-Newton iteration
SIXTH = 1.0 / 6.0
# the run's constants (``setup``, ``setup_step``) and the memory carried from step to
# step (``start``, ``remember``), tuples read by these indices
C_DT, C_BLADES, C_HALF_DT, C_SIXTH_DT2, C_THIRD_DT2, C_INV_JAC_PHI = range(6)
C_INV_JAC_U_FREE, C_INV_JAC_U_CUT, C_CONVERGED_U, C_CONVERGED_PHI = range(6, 10)
C_CUT_SCALE_U, C_CUT_SCALE_PHI, C_MOVE_LIMIT, N_CONSTANTS = range(10, 14)
# the accelerations; their rests (without the cutting term) now, one and two steps
# back; the steps since a mode switch; the cutting terms' scales; the law's factors
M_A_U, M_A_PHI, M_S_U, M_S_PHI, M_S_U_PREV, M_S_PHI_PREV, M_S_U_PREV2 = range(7)
M_S_PHI_PREV2, M_HISTORY, M_CUT_U, M_CUT_PHI, M_F_T, M_F_W, N_MEMORY = range(7, 14)


@leaf
def end_state(u_base, v_base, p0, p_turn, w_base, a_u1, a_phi1, sixth_dt2, half_dt):
    """(U, U̇, Φ, Φ̇) at the end of a step with end accelerations a₁.

    x₁ = [x₀ + h v₀ + h² a₀/3] + (h²/6) a₁ and v₁ = [v₀ + h a₀/2] + (h/2) a₁, the brackets
    computed once per step (``u_base``, ``v_base``, ``w_base``; for the angle, the turn
    ``p_turn`` = h Φ̇₀ + h² Φ̈₀/3, added to Φ₀ last, so that the turn keeps its digits).
    """
    u1 = u_base + sixth_dt2 * a_u1
    v1 = v_base + half_dt * a_u1
    p1 = p0 + (p_turn + sixth_dt2 * a_phi1)
    w1 = w_base + half_dt * a_phi1
    return u1, v1, p1, w1


@leaf
def within(x0, v0, a0, jerk, tau):
    """(x, ẋ, ẍ) a time ``tau`` into a step: the method's own interpolant.

    The method takes the acceleration linear over a step of length h, from a₀ to a₁, so
    ``jerk`` = (a₁ − a₀)/h; integrated, x(τ) = x₀ + τ v₀ + τ² a₀/2 + τ³ jerk/6, which at
    τ = h is the step's x₁ (and ẋ(h) its v₁). A coarse step fills the stored steps
    inside it with these values.
    """
    x = x0 + tau * (v0 + tau * (0.5 * a0 + tau * (SIXTH * jerk)))
    v = v0 + tau * (a0 + 0.5 * tau * jerk)
    return x, v, a0 + tau * jerk


@leaf
def present_accelerations(mem):
    """(Ü, Φ̈) of the present state, from the memory of the last step."""
    return mem[M_A_U], mem[M_A_PHI]


def _make_constants(law):
    """``setup`` and ``setup_step``: the run's constants for steps of dt, or of h."""
    cutting_per_depth = law.cutting_per_depth

    @leaf
    def setup(par, lp):
        """Constants of a run's steps of dt: step fractions, quasi-Newton derivatives,
        scales."""
        return setup_step(par, lp, par[P_DT])

    @leaf
    def setup_step(par, lp, dt):
        """The same constants for steps of length ``dt`` (a coarse step's, kernel.py)."""
        n = par[P_BLADES]
        kw, ktc = cutting_per_depth(lp)
        tol = par[P_ITER_TOL]
        half_dt_ca = 0.5 * dt * par[P_CA] / par[P_MASS]
        sixth_dt2 = dt * dt / 6.0
        third_dt2 = dt * dt / 3.0
        half_dt = 0.5 * dt
        # reciprocals of the quasi-Newton derivatives (axial: without and with the cutting
        # stiffness) and of the scales of the convergence test
        inv_jacobian_phi = 1.0 / (
            1.0 + 0.5 * dt * par[P_CT] / par[P_INERTIA] + sixth_dt2 * par[P_KT] / par[P_INERTIA]
        )
        inv_jacobian_u_free = 1.0 / (1.0 + half_dt_ca + sixth_dt2 * par[P_KA] / par[P_MASS])
        inv_jacobian_u_cut = 1.0 / (
            1.0 + half_dt_ca + sixth_dt2 * (par[P_KA] + n * kw) / par[P_MASS]
        )
        converged_u = QN_CONTRACTION * dt / (par[P_V0] * tol)
        converged_phi = QN_CONTRACTION * dt / (par[P_OMEGA0] * tol)
        cut_scale_phi = ktc * par[P_INV_INERTIA]
        cut_scale_u = kw * par[P_INV_MASS]
        # the look-up of a step-averaged law is moved by its derivative only where the
        # move is within the iteration tolerance (relative to the stationary depth of
        # cut): its error, of second order in a move that small, is then far below what
        # the iteration accepts, which its convergence test could not see; a larger move
        # repeats the look-up. A formulation whose moves are exact within a piece
        # (``EXACT_MOVE``: the surface, linear between its nodes) has no such error, and
        # takes the move at any size
        d0 = 2.0 * math.pi * par[P_V0] / par[P_OMEGA0]
        move_limit = tol * d0
        return (
            dt, n, half_dt, sixth_dt2, third_dt2, inv_jacobian_phi, inv_jacobian_u_free,
            inv_jacobian_u_cut, converged_u, converged_phi, cut_scale_u, cut_scale_phi,
            move_limit,
        )  # fmt: skip

    return setup, setup_step


def _make_memory():
    """``remember``, ``restart`` and ``start``: the predictor's memory."""

    @leaf
    def remember(cst, mem, a_u, a_phi, d1, f_t, f_w, branches, changed):
        """The predictor's memory after a step: the accelerations split into the cutting
        term c d f and the rest, for the last three steps, and the steps since a mode
        switch."""
        cut_scale_u, cut_scale_phi = cst[C_CUT_SCALE_U], cst[C_CUT_SCALE_PHI]
        _, _, s_u, s_phi, s_u_prev, s_phi_prev, _, _, history_steps, _, _, _, _ = mem
        cut_phi = branches[BR_CUT_TORQUE] * cut_scale_phi
        cut_u = branches[BR_CUT_WEIGHT] * cut_scale_u
        history_steps = 0 if changed else history_steps + 1
        return (
            a_u, a_phi, a_u + cut_u * d1 * f_w, a_phi + cut_phi * d1 * f_t, s_u, s_phi,
            s_u_prev, s_phi_prev, history_steps, cut_u, cut_phi, f_t, f_w,
        )  # fmt: skip

    @leaf
    def restart(cst, mem, d, branches):
        """The memory for steps of another length (``cst``) from the present state: its
        accelerations and factors, no history, so the predictor starts constant."""
        a_u, a_phi, f_t, f_w = mem[M_A_U], mem[M_A_PHI], mem[M_F_T], mem[M_F_W]
        return remember(cst, mem, a_u, a_phi, d, f_t, f_w, branches, True)

    @leaf
    def start(cst, a_u, a_phi, d, f_t, f_w, branches):
        """The memory at t = 0: no history, so the predictor starts constant."""
        cut_phi = branches[BR_CUT_TORQUE] * cst[C_CUT_SCALE_PHI]
        cut_u = branches[BR_CUT_WEIGHT] * cst[C_CUT_SCALE_U]
        s_u, s_phi = a_u + cut_u * d * f_w, a_phi + cut_phi * d * f_t
        return a_u, a_phi, s_u, s_phi, s_u, s_phi, s_u, s_phi, FIRST, cut_u, cut_phi, f_t, f_w

    return remember, restart, start


def _make_predictor(law, depth):
    """``predict``: the step's start for the iteration. The parts of the end state that
    the end accelerations do not change, the predicted end accelerations, the law's
    factors over the step, and for a step-averaged law whose factors moved the look-up
    at the predicted end (``prediction``, which the first evaluation moves)."""
    factors, step_averaged, depth_of = law.factors, law.STEP_AVERAGED, depth.depth

    @part
    def predict(par, lp, rows, phases, pos, vel, ang, spd, dep, surface, i, t1, j_lag, lower_node, lower_old, cst, mem, stride):  # fmt: skip  # noqa: E501
        dt, half_dt, sixth_dt2 = cst[C_DT], cst[C_HALF_DT], cst[C_SIXTH_DT2]
        third_dt2 = cst[C_THIRD_DT2]
        (
            a_u, a_phi, s_u, s_phi, s_u_prev, s_phi_prev, s_u_prev2, s_phi_prev2,
            history_steps, cut_u, cut_phi, f_t, f_w,
        ) = mem  # fmt: skip
        u0_, v0_, p0_, w0_ = pos[i], vel[i], ang[i], spd[i]
        # the parts of the end state that the end accelerations do not change, so that
        # each candidate state costs one multiplication and addition per variable (the
        # step is one chain of dependent operations: no divisions on it)
        u_base = u0_ + dt * v0_ + third_dt2 * a_u
        v_base = v0_ + half_dt * a_u
        p_turn = dt * w0_ + third_dt2 * a_phi
        w_base = w0_ + half_dt * a_phi
        # predictor. The accelerations are split into the cutting term c d f, where f is
        # the law's factor (for a step-averaged law noisy from step to step), and the
        # rest: the rest and d are extrapolated from the last three steps (unless a mode
        # switched), f is taken at the predicted end of the step. The corrections move
        # that end by O(h³) rad, far below a chip angle, so f is kept for them.
        if history_steps >= 3:
            su1 = 3.0 * (s_u - s_u_prev) + s_u_prev2
            sp1 = 3.0 * (s_phi - s_phi_prev) + s_phi_prev2
            d_pred = 3.0 * (dep[i] - dep[i - stride]) + dep[i - 2 * stride]
        else:
            su1, sp1, d_pred = s_u, s_phi, dep[i]
        ap1 = sp1 - cut_phi * d_pred * f_t
        au1 = su1 - cut_u * d_pred * f_w
        p1_a, u1_a, d_a, j_a, lag_a, dd_a, dlag_a = 0.0, 0.0, 0.0, FIRST, 0.0, 0.0, 0.0
        key_a = math.nan
        # the law's factors over the angle turned to the end predicted with the previous
        # step's factors. For a step-averaged law whose factors moved, the look-up at
        # that end does not wait for them (the processor computes the two side by side),
        # and the first evaluation moves it to the angle the new factors give through its
        # derivative (see move_limit). Where they did not move (every row at its mean in
        # both steps), the first candidate is the predicted end itself, and its look-up
        # is left to the first evaluation, which takes it unmoved: the same values
        turned = p_turn + sixth_dt2 * ap1
        f_t_new, f_w_new = factors(lp, rows, phases, turned, dep[i])
        predicted = step_averaged and (f_t_new != f_t or f_w_new != f_w)
        if predicted:
            p1_a = p0_ + turned
            u1_a = u_base + sixth_dt2 * au1
            d_a, j_a, lag_a, dd_a, dlag_a, key_a = depth_of(
                par, pos, vel, ang, spd, surface, i, t1, u1_a, v_base + half_dt * au1,
                p1_a, w_base + half_dt * ap1, dt, j_lag, lower_node, lower_old,
            )  # fmt: skip
        f_t, f_w = f_t_new, f_w_new
        ap1 = sp1 - cut_phi * d_pred * f_t
        au1 = su1 - cut_u * d_pred * f_w
        bases = (u_base, v_base, p_turn, w_base)
        prediction = (predicted, p1_a, u1_a, d_a, j_a, lag_a, dd_a, dlag_a, key_a)
        return bases, au1, ap1, f_t, f_w, prediction

    return predict


def _make_evaluation(law, depth):
    """``evaluate``: one evaluation of a candidate end state and the quasi-Newton
    update of the end accelerations it gives."""
    switching, forces = law.switching, law.forces
    depth_of, same_piece, exact_move = depth.depth, depth.same_piece, depth.EXACT_MOVE

    @part
    def evaluate(par, lp, pos, vel, ang, spd, surface, i, t1, j_lag, lower_node, lower_old, stick, rest, cst, bases, p0_, au1, ap1, f_t, f_w, prediction, first, branches):  # fmt: skip  # noqa: E501
        u_base, v_base, p_turn, w_base = bases
        sixth_dt2, half_dt, n = cst[C_SIXTH_DT2], cst[C_HALF_DT], cst[C_BLADES]
        predicted, p1_a, u1_a, d_a, j_a, lag_a, dd_a, dlag_a, key_a = prediction
        u1, v1, p1, w1 = end_state(u_base, v_base, p0_, p_turn, w_base, au1, ap1, sixth_dt2, half_dt)  # fmt: skip  # noqa: E501
        shift = p1 - p1_a
        if (
            predicted
            and first
            and (exact_move or abs(dd_a * shift) <= cst[C_MOVE_LIMIT])
            and same_piece(par, p1, key_a)
        ):
            d1 = d_a + n * (u1 - u1_a) + dd_a * shift
            j_new = j_a
            lag = lag_a + dlag_a * shift
        else:
            d1, j_new, lag, _, _, _ = depth_of(
                par, pos, vel, ang, spd, surface, i, t1, u1, v1, p1, w1, cst[C_DT], j_lag,
                lower_node, lower_old,
            )  # fmt: skip
        if first:
            branches = switching(d1, v1, w1, stick, rest)
        weight, torque = forces(par, lp, t1, u1, d1, f_t, f_w, branches, stick, rest)
        au_new, ap_new = accelerations(par, t1, u1, v1, p1, w1, weight, torque, stick, rest)
        # quasi-Newton update: the residual divided by the derivative of the linear
        # (damping, stiffness, cutting-stiffness) part with respect to a₁
        inv_jacobian_u = (
            cst[C_INV_JAC_U_CUT] if branches[BR_CUT_WEIGHT] > 0.0 else cst[C_INV_JAC_U_FREE]
        )
        step_u = (au_new - au1) * inv_jacobian_u
        step_phi = (ap_new - ap1) * cst[C_INV_JAC_PHI]
        # the error left after the update is the step times the contraction of the
        # quasi-Newton iteration, bounded by QN_CONTRACTION (the couplings it leaves
        # out, through the delayed look-up, are that much weaker); once it is below
        # the tolerance on the end velocities (relative to V0 and Ω0), the state is
        # rebuilt from the updated accelerations and accepted
        converged = (
            max(abs(step_u) * cst[C_CONVERGED_U], abs(step_phi) * cst[C_CONVERGED_PHI]) < 1.0
        )
        state = (u1, v1, p1, w1, d1, j_new, lag)
        return state, au1 + step_u, ap1 + step_phi, au_new, ap_new, branches, converged

    return evaluate


def _make_step(law, depth):
    """``step``: one step of the method (the iteration to its end accelerations)."""
    switching = law.switching
    predict, evaluate = _make_predictor(law, depth), _make_evaluation(law, depth)

    @part
    def step(
        par, lp, rows, phases, pos, vel, ang, spd, dep, surface, i, t1, j_lag, lower_node,
        lower_old, stick, rest, max_iterations, cst, mem, stride,
    ):  # fmt: skip
        """One step from step i: (U, U̇, Φ, Φ̇, d, lag index, t_n, f_t, f_w, Ü, Φ̈,
        branches, force evaluations, whether the bit stops at U̇ = 0 inside the step) at
        its end, before the contact logic.

        The step's length is the constants' (``cst``, from ``setup`` or ``setup_step``);
        ``stride`` is the number of stored steps it spans, so that the predictor reads
        the depth of cut of the last steps of its own length (``mem`` is theirs).

        The branches are chosen at the first candidate end state. A pass that ends
        against the wear flats' branch it was solved with (eq. 7's H(U̇): unloaded, yet
        the bit ends moving down; loaded, yet it rises from U̇ ≤ 0) is solved again with
        the branches of its end state: the flats' flipped, and any other whose condition
        changed across the pass. A loaded pass from U̇ > 0 that ends rising is a
        reversal inside the step, which the contact logic settles (it rests, or stops,
        or, pulled up, keeps W_f to the step's end: a first-order error at the event).
        If the second pass contradicts its branch too, neither direction of motion is
        consistent: the bit stops at U̇ = 0 inside the step (Filippov's sliding on the
        switching surface), and the contact logic holds it there (``stops``), from the
        unloaded pass, which crosses U̇ = 0. Without convergence (a step across a switch)
        the last evaluated state and its accelerations are kept; the contact logic
        resolves the switch.
        """
        bases, au1, ap1, f_t, f_w, prediction = predict(
            par, lp, rows, phases, pos, vel, ang, spd, dep, surface, i, t1, j_lag,
            lower_node, lower_old, cst, mem, stride,
        )  # fmt: skip
        u_base, v_base, p_turn, w_base = bases
        p0_, v0_ = ang[i], vel[i]
        sixth_dt2, half_dt = cst[C_SIXTH_DT2], cst[C_HALF_DT]
        branches = (0.0, 0.0, 0.0, 0.0)
        state = (0.0, 0.0, 0.0, 0.0, 0.0, j_lag, 0.0)
        au_new, ap_new = au1, ap1
        evaluations = 0
        resolved_again = False
        stops = False
        first_state = (0.0, 0.0, 0.0, 0.0, 0.0, j_lag, 0.0)
        first_accelerations, first_branches = (0.0, 0.0), branches
        iteration = 0
        for _ in range(2 * max_iterations):
            first = iteration == 0 and not resolved_again
            state, au1, ap1, au_new, ap_new, branches, converged = evaluate(
                par, lp, pos, vel, ang, spd, surface, i, t1, j_lag, lower_node, lower_old,
                stick, rest, cst, bases, p0_, au1, ap1, f_t, f_w, prediction, first, branches,
            )  # fmt: skip
            evaluations += 1
            iteration += 1
            if converged:
                u1, v1, p1, w1 = end_state(
                    u_base, v_base, p0_, p_turn, w_base, au1, ap1, sixth_dt2, half_dt
                )
                state = (u1, v1, p1, w1, state[4], state[5], state[6])
                au_new, ap_new = au1, ap1
            if converged or iteration >= max_iterations:
                v1, d1 = state[1], state[4]
                unloaded_sinks = branches[BR_FRICTION_WEIGHT] == 0.0 and v1 > 0.0
                loaded_rises = branches[BR_FRICTION_WEIGHT] != 0.0 and v0_ <= 0.0 and v1 < 0.0
                if resolved_again:
                    if loaded_rises:
                        stops = True
                        state = first_state
                        (au_new, ap_new), branches = first_accelerations, first_branches
                    elif unloaded_sinks:
                        stops = True
                    break
                if rest or not d1 > 0.0 or not (unloaded_sinks or loaded_rises):
                    break
                first_state = state
                first_accelerations, first_branches = (au_new, ap_new), branches
                branches = switching(d1, v1, state[3], stick, rest)
                resolved_again = True
                iteration = 0
        u1, v1, p1, w1, d1, j_new, lag = state
        return (
            u1, v1, p1, w1, d1, j_new, lag, f_t, f_w, au_new, ap_new, branches, evaluations, stops
        )  # fmt: skip

    return step


def make(law, depth):
    """The step of the method for the law's and the formulation's kernel functions."""
    setup, setup_step = _make_constants(law)
    remember, restart, start = _make_memory()
    step = _make_step(law, depth)
    return types.SimpleNamespace(
        NAME=NAME,
        IMPLICIT=True,
        COARSE=True,
        setup=setup,
        setup_step=setup_step,
        within=within,
        restart=restart,
        present_accelerations=present_accelerations,
        start=start,
        step=step,
        remember=remember,
    )
