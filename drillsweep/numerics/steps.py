"""The steps of the kernel's loop: a step of dt, the integrator's coarse steps, RK4's
higher-order coarse steps, and the commit of the stored steps a step spans.

Each kind of kernel is made of three pieces of the same call (``kernel.py`` runs the
loop over them, so the loop reads the same for every kernel and only the chosen pieces
are compiled):

* ``prepare(par, opt, lp, mem) -> (consts, coarse_state)``: the kind's run constants
  and the initial state of its own memory;
* ``take(par, lp, rows, phases, pos, vel, ang, spd, dep, wob, tob, surface, events, i,
  n_steps, to_block, consts, motion, coarse_state) -> (stride, taken, end, motion,
  coarse_state, evaluations)``: one step from stored step i, of ``stride`` stored steps;
* ``commit(par, lp, rows, phases, pos, vel, ang, spd, dep, wob, tob, flags, surface,
  events, i, stride, taken, end, motion, max_lag, early_stop, acc, before, consts,
  coarse_state) -> (motion, max_lag, acc, before, coarse_state)``: the stored steps
  i+1 .. i+stride written, the delayed look-up's and the law's state moved on over them.

``motion`` = (stick, rest, branches, mem, j_lag, lower_node, lower_old) is what a step
starts from: the contact state, the contact laws' branches, the integrator's memory and
the depth-of-cut formulation's place in the history. ``end`` = (U, U̇, Φ, Φ̇, d, lag
index, t_n, Ü, Φ̈) is the state at a step's end. ``taken`` says that a higher-order
coarse step's fill wrote the stored steps inside it.
"""

import math

from . import breaks, contacts
from .jit import FIRST, NO, cold, leaf, part
from .layout import (
    F_LOOSE,
    F_REST,
    F_STICK,
    O_COARSE,
    O_COARSE_AFTER_EVENTS,
    O_MAX_ITER,
    P_BLADES,
    P_DT,
    P_OMEGA0,
    P_V0,
)
from .motion import accelerations, reactions
from .statistics import accumulate

# a coarse step is taken only where the depth of cut stays above this share of d0
COARSE_DEPTH_MARGIN = 0.25


@leaf
def blade_surface(u0, d0, u1, d1, blades, inv_h):
    """The surface the blade meets, n U − d, at a coarse step's start and its rate: linear
    in time over the step, the depth of cut inside is n U(τ) − that."""
    back0 = blades * u0 - d0
    return back0, (blades * u1 - d1 - back0) * inv_h


def make_fine_step(law, integrator, depth):
    """The step of dt: the integrator's step, the contact logic at its end (``contacts``),
    and the accelerations of the settled end. ``fine(...) -> (end, motion, evaluations)``."""
    switching, factors, holding_limits = law.switching, law.factors, law.holding_limits
    forces = law.forces
    depth_of, step, remember = depth.depth, integrator.step, integrator.remember
    resolve = contacts.resolve

    @cold
    def after_switch(par, lp, rows, phases, pos, vel, ang, spd, dep, surface, i, t1, u1, v1, p1, w1, j_lag, lower_node, lower_old, p0, stick, rest):  # fmt: skip  # noqa: E501
        """(d, lag index, t_n, f_t, f_w, branches, Ü, Φ̈) of an end the contact logic
        moved (a stop, a rest, a release): called, not inlined, as it is rare."""
        d1, j_new, lag, _, _, _ = depth_of(
            par, pos, vel, ang, spd, surface, i, t1, u1, v1, p1, w1, par[P_DT], j_lag,
            lower_node, lower_old,
        )  # fmt: skip
        f_t, f_w = factors(lp, rows, phases, p1 - p0, dep[i])
        branches = switching(d1, v1, w1, stick, rest)
        weight, torque = forces(par, lp, t1, u1, d1, f_t, f_w, branches, stick, rest)
        a_u, a_phi = accelerations(par, t1, u1, v1, p1, w1, weight, torque, stick, rest)
        return d1, j_new, lag, f_t, f_w, branches, a_u, a_phi

    if integrator.IMPLICIT:

        @leaf
        def unmoved_end(par, lp, t1, u1, v1, p1, w1, d1, f_t, f_w, stick, rest, branches, au1, ap1):  # fmt: skip  # noqa: E501
            """An implicit step's end accelerations are its own."""
            return branches, au1, ap1

    else:

        @leaf
        def unmoved_end(par, lp, t1, u1, v1, p1, w1, d1, f_t, f_w, stick, rest, branches, au1, ap1):  # fmt: skip  # noqa: E501
            """An explicit step's end accelerations are evaluated at its end."""
            branches = switching(d1, v1, w1, stick, rest)
            weight, torque = forces(par, lp, t1, u1, d1, f_t, f_w, branches, stick, rest)
            a_u, a_phi = accelerations(par, t1, u1, v1, p1, w1, weight, torque, stick, rest)
            return branches, a_u, a_phi

    @part
    def fine(par, lp, rows, phases, pos, vel, ang, spd, dep, surface, i, max_iterations, cst, motion):  # fmt: skip  # noqa: E501
        stick, rest, branches, mem, j_lag, lower_node, lower_old = motion
        u0, v0, p0, w0 = pos[i], vel[i], ang[i], spd[i]
        t1 = (i + 1) * par[P_DT]
        u1, v1, p1, w1, d1, j_new, lag, f_t, f_w, au1, ap1, branches, used, stops = step(
            par, lp, rows, phases, pos, vel, ang, spd, dep, surface, i, t1, j_lag,
            lower_node, lower_old, stick, rest, max_iterations, cst, mem, 1,
        )  # fmt: skip
        limits = holding_limits(lp, d1, f_t, f_w)
        u1, v1, p1, w1, stick, rest, changed = resolve(
            par, limits, t1, u0, v0, p0, w0, u1, v1, p1, w1, d1, stick, rest, stops
        )
        if changed:
            d1, j_new, lag, f_t, f_w, branches, a_u, a_phi = after_switch(
                par, lp, rows, phases, pos, vel, ang, spd, dep, surface, i, t1, u1, v1, p1,
                w1, j_lag, lower_node, lower_old, p0, stick, rest,
            )  # fmt: skip
        else:
            branches, a_u, a_phi = unmoved_end(
                par, lp, t1, u1, v1, p1, w1, d1, f_t, f_w, stick, rest, branches, au1, ap1
            )
        mem = remember(cst, mem, a_u, a_phi, d1, f_t, f_w, branches, changed)
        end = (u1, v1, p1, w1, d1, j_new, lag, a_u, a_phi)
        return end, (stick, rest, branches, mem, j_lag, lower_node, lower_old), used

    return fine


def make_store(law, depth):
    """``store``: the flags of stored step ik, and the formulation's and the law's state
    moved on to it (the step's values are written before)."""
    commit_depth, advance, in_contact = depth.commit, law.advance, contacts.in_contact

    @leaf
    def store(par, lp, rows, phases, vel, spd, dep, flags, surface, ik, uk, pk, u_prev, p_prev, motion, j_new, lag, max_lag, early_stop, acc, before):  # fmt: skip  # noqa: E501
        stick, rest, branches, mem, j_lag, lower_node, lower_old = motion
        dk = dep[ik]
        flag = 0
        if stick:
            flag |= F_STICK
        if rest:
            flag |= F_REST
        if not in_contact(dk, rest):
            flag |= F_LOOSE
        flags[ik] = flag
        j_lag, lower_node, lower_old, max_lag = commit_depth(
            par, surface, p_prev, u_prev, pk, uk, j_new, lag, j_lag, lower_node, lower_old,
            max_lag,
        )  # fmt: skip
        advance(lp, rows, phases, pk - p_prev, dep[ik - 1])
        if early_stop:
            acc = accumulate(acc, spd[ik], dk, vel[ik], flag, before)
            before = flag
        motion = (stick, rest, branches, mem, j_lag, lower_node, lower_old)
        return motion, max_lag, acc, before

    return store


def make_fine_steps_only(law, integrator, depth):
    """(prepare, take, commit) of a kernel without coarse steps: every step one of dt."""
    fine = make_fine_step(law, integrator, depth)
    store = make_store(law, depth)
    setup = integrator.setup

    @cold
    def prepare(par, opt, lp, mem):
        return (setup(par, lp), opt[O_MAX_ITER]), (FIRST,)

    @leaf
    def take(par, lp, rows, phases, pos, vel, ang, spd, dep, wob, tob, surface, events, i, n_steps, to_block, consts, motion, coarse_state):  # fmt: skip  # noqa: E501
        cst, max_iterations = consts
        end, motion, used = fine(
            par, lp, rows, phases, pos, vel, ang, spd, dep, surface, i, max_iterations, cst,
            motion,
        )  # fmt: skip
        return 1, False, end, motion, coarse_state, used

    @leaf
    def commit(par, lp, rows, phases, pos, vel, ang, spd, dep, wob, tob, flags, surface, events, i, stride, taken, end, motion, max_lag, early_stop, acc, before, consts, coarse_state):  # fmt: skip  # noqa: E501
        u1, v1, p1, w1, d1, j_new, lag, a_u, a_phi = end
        ik = i + 1
        pos[ik], vel[ik], ang[ik], spd[ik], dep[ik] = u1, v1, p1, w1, d1
        wob[ik], tob[ik] = reactions(par, ik * par[P_DT], u1, v1, p1, w1, a_u, a_phi)
        motion, max_lag, acc, before = store(
            par, lp, rows, phases, vel, spd, dep, flags, surface, ik, u1, p1, pos[i], ang[i],
            motion, j_new, lag, max_lag, early_stop, acc, before,
        )  # fmt: skip
        return motion, max_lag, acc, before, coarse_state

    return prepare, take, commit


@part
def may_attempt(i, n_steps, to_block, coarse, motion, a_u0, a_phi0, dep_i, v0, w0, d_margin, h):  # fmt: skip  # noqa: E501
    """Whether a coarse step may start at stored step i (both kinds): more than one
    stored step long, not stuck, not at rest, within the run and the check interval,
    clear of every switch of the contact laws."""
    stick, rest = motion[0], motion[1]
    return (
        coarse > 1
        and not stick
        and not rest
        and i + coarse <= n_steps
        and (to_block < 0 or to_block >= coarse)
        and contacts.far_from_switches(v0, a_u0, w0, a_phi0, dep_i, d_margin, h)
    )


@part
def coarse_constants(par, opt):
    """(stored steps a coarse step spans, its length h [s], the depth-of-cut margin
    [m], 1/h)."""
    coarse = opt[O_COARSE]
    h = coarse * par[P_DT]
    d0 = 2.0 * math.pi * par[P_V0] / par[P_OMEGA0]
    return coarse, h, COARSE_DEPTH_MARGIN * d0, 1.0 / h


def make_coarse_steps(law, integrator, depth):
    """(prepare, take, commit) of a kernel with coarse steps of the integrator's own
    method (``opt[O_COARSE]`` stored steps each) in smooth phases, steps of dt elsewhere.

    A coarse step is kept where nothing switched inside it: the velocities keep their
    signs, the branches it was solved with are those of its end, and the depth of cut
    stays above the margin at every stored step inside; its end accelerations are the
    step's, and the stored steps inside are filled with the method's own interpolant
    (``within``), the depth of cut with the surface the blade meets linear in time.
    Discarded, the step of dt is taken instead, and the next attempt not before a coarse
    step's length has passed. ``coarse_state`` = (the predictor's memory of coarse steps
    in a row, whether the last step was one, the step of the next attempt, the
    accelerations at the last coarse step's start).
    """
    fine = make_fine_step(law, integrator, depth)
    setup, setup_step, step = integrator.setup, integrator.setup_step, integrator.step
    remember, restart, within = integrator.remember, integrator.restart, integrator.within
    present_accelerations, switching = integrator.present_accelerations, law.switching
    far_from_switches, keeps_sign = contacts.far_from_switches, contacts.keeps_sign

    @part
    def stays_in_contact(u0, v0, a0, a1, d0, u1, d1, blades, dt, coarse, inv_h, d_margin):
        """Whether the depth of cut the step fills in (``blade_surface``, with U the
        method's cubic) stays above ``d_margin`` at every stored step inside it."""
        back0, back_rate = blade_surface(u0, d0, u1, d1, blades, inv_h)
        jerk = (a1 - a0) * inv_h
        for k in range(1, coarse):
            tau = k * dt
            u, _, _ = within(u0, v0, a0, jerk, tau)
            if blades * u - (back0 + back_rate * tau) <= d_margin:
                return False
        return True

    @cold
    def prepare(par, opt, lp, mem):
        coarse, h, d_margin, inv_h = coarse_constants(par, opt)
        consts = (setup(par, lp), opt[O_MAX_ITER], coarse, h, setup_step(par, lp, h), d_margin, inv_h)  # fmt: skip  # noqa: E501
        return consts, (mem, False, FIRST, 0.0, 0.0)

    @part
    def take(par, lp, rows, phases, pos, vel, ang, spd, dep, wob, tob, surface, events, i, n_steps, to_block, consts, motion, coarse_state):  # fmt: skip  # noqa: E501
        cst, max_iterations, coarse, h, cst_coarse, d_margin, inv_h = consts
        mem_coarse, in_a_row, retry_at, start_u, start_phi = coarse_state
        stick, rest, branches, mem, j_lag, lower_node, lower_old = motion
        u0, v0, w0 = pos[i], vel[i], spd[i]
        a_u0, a_phi0 = present_accelerations(mem)
        used = 0
        if i >= retry_at and may_attempt(
            i, n_steps, to_block, coarse, motion, a_u0, a_phi0, dep[i], v0, w0, d_margin, h
        ):
            if not in_a_row:
                mem_coarse = restart(cst_coarse, mem, dep[i], branches)
            t1 = (i + coarse) * par[P_DT]
            u1, v1, p1, w1, d1, j_new, lag, f_t, f_w, au1, ap1, ends, used, stops = step(
                par, lp, rows, phases, pos, vel, ang, spd, dep, surface, i, t1, j_lag,
                lower_node, lower_old, stick, rest, max_iterations, cst_coarse, mem_coarse,
                coarse,
            )  # fmt: skip
            if (
                not stops
                and used < max_iterations
                and v1 * v0 > 0.0
                and w1 * w0 > 0.0
                and far_from_switches(v1, au1, w1, ap1, d1, d_margin, h)
                and keeps_sign(v0, a_u0, au1, h)
                and keeps_sign(w0, a_phi0, ap1, h)
                and ends == switching(d1, v1, w1, NO, NO)
                and stays_in_contact(
                    u0,
                    v0,
                    a_u0,
                    au1,
                    dep[i],
                    u1,
                    d1,
                    par[P_BLADES],
                    par[P_DT],
                    coarse,
                    inv_h,
                    d_margin,
                )  # fmt: skip
            ):
                mem_coarse = remember(cst_coarse, mem_coarse, au1, ap1, d1, f_t, f_w, ends, False)
                mem = remember(cst, mem, au1, ap1, d1, f_t, f_w, ends, True)
                end = (u1, v1, p1, w1, d1, j_new, lag, au1, ap1)
                motion = (stick, rest, ends, mem, j_lag, lower_node, lower_old)
                return coarse, False, end, motion, (mem_coarse, True, retry_at, a_u0, a_phi0), used  # fmt: skip  # noqa: E501
            retry_at = i + coarse
        end, motion, used_fine = fine(
            par, lp, rows, phases, pos, vel, ang, spd, dep, surface, i, max_iterations, cst,
            motion,
        )  # fmt: skip
        return 1, False, end, motion, (mem_coarse, False, retry_at, start_u, start_phi), used + used_fine  # fmt: skip  # noqa: E501

    return prepare, take, _coarse_commit(law, integrator, depth)


def _coarse_commit(law, integrator, depth):
    """The commit of an integrator's coarse step: its stored steps inside on the
    method's interpolant, the depth of cut with the surface the blade meets linear in
    time."""
    store, within = make_store(law, depth), integrator.within

    @part
    def commit(par, lp, rows, phases, pos, vel, ang, spd, dep, wob, tob, flags, surface, events, i, stride, taken, end, motion, max_lag, early_stop, acc, before, consts, coarse_state):  # fmt: skip  # noqa: E501
        u1, v1, p1, w1, d1, j_new, lag, a_u, a_phi = end
        inv_h = consts[6]
        start_u, start_phi = coarse_state[3], coarse_state[4]
        dt, blades = par[P_DT], par[P_BLADES]
        u0, v0, p0, w0 = pos[i], vel[i], ang[i], spd[i]
        back0, back_rate, jerk_u, jerk_phi = 0.0, 0.0, 0.0, 0.0
        if stride > 1:
            back0, back_rate = blade_surface(u0, dep[i], u1, d1, blades, inv_h)
            jerk_u = (a_u - start_u) * inv_h
            jerk_phi = (a_phi - start_phi) * inv_h
        u_prev, p_prev = u0, p0
        for k in range(1, stride + 1):
            ik = i + k
            if k < stride:
                tau = k * dt
                uk, vk, auk = within(u0, v0, start_u, jerk_u, tau)
                pk, wk, apk = within(p0, w0, start_phi, jerk_phi, tau)
                dk = blades * uk - (back0 + back_rate * tau)
                tk = ik * dt
            else:
                uk, vk, pk, wk, dk, auk, apk, tk = u1, v1, p1, w1, d1, a_u, a_phi, ik * dt
            pos[ik], vel[ik], ang[ik], spd[ik], dep[ik] = uk, vk, pk, wk, dk
            wob[ik], tob[ik] = reactions(par, tk, uk, vk, pk, wk, auk, apk)
            motion, max_lag, acc, before = store(
                par, lp, rows, phases, vel, spd, dep, flags, surface, ik, uk, pk, u_prev,
                p_prev, motion, j_new, lag, max_lag, early_stop, acc, before,
            )  # fmt: skip
            u_prev, p_prev = uk, pk
        return motion, max_lag, acc, before, coarse_state

    return commit


def make_higher_order_steps(law, integrator, depth, coarse_method):
    """(prepare, take, commit) of a kernel with RK4's coarse steps (``coarse_method``, a
    namespace of ``rk4.make_coarse``) in smooth phases, steps of dt elsewhere.

    A coarse step holds the law's factors constant, so it is taken only where they are
    steady at every stored step it spans; not across the images of the kick and of the
    contact events the history holds, which would cost RK4 its order (``breaks.py``);
    by default only before the run's first contact event (``opt[O_COARSE_AFTER_EVENTS]``).
    Its fill writes the stored steps inside as it checks them. ``coarse_state`` = (the
    step of the next attempt, the events recorded, the largest angle of an event the
    ring has overwritten).
    """
    fine = make_fine_step(law, integrator, depth)
    setup, remember = integrator.setup, integrator.remember
    present_accelerations, factors = integrator.present_accelerations, law.factors
    factors_are_steady = law.factors_are_steady
    coarse_step, fill = coarse_method.coarse_step, coarse_method.fill
    meets_break, far_from_switches = breaks.meets_break, contacts.far_from_switches

    @cold
    def prepare(par, opt, lp, mem):
        coarse, h, d_margin, _ = coarse_constants(par, opt)
        sector = 2.0 * math.pi / par[P_BLADES]
        after_events = opt[O_COARSE_AFTER_EVENTS] != 0
        consts = (setup(par, lp), opt[O_MAX_ITER], coarse, h, d_margin, sector, after_events)
        return consts, (FIRST, FIRST, -math.inf)

    @part
    def take(par, lp, rows, phases, pos, vel, ang, spd, dep, wob, tob, surface, events, i, n_steps, to_block, consts, motion, coarse_state):  # fmt: skip  # noqa: E501
        cst, max_iterations, coarse, h, d_margin, sector, after_events = consts
        retry_at, n_events, lost_hi = coarse_state
        stick, rest, branches, mem, j_lag, lower_node, lower_old = motion
        dt = par[P_DT]
        p0, v0, w0 = ang[i], vel[i], spd[i]
        a_u0, a_phi0 = present_accelerations(mem)
        used = 0
        if (
            (n_events == 0 or after_events)
            and i >= retry_at
            and may_attempt(
                i,
                n_steps,
                to_block,
                coarse,
                motion,
                a_u0,
                a_phi0,
                dep[i],
                v0,
                w0,
                d_margin,
                h,
            )  # fmt: skip
        ):
            if factors_are_steady(lp, rows, w0 * dt, dep[i]):
                f_t, f_w = factors(lp, rows, phases, w0 * dt, dep[i])
                (
                    u1, v1, p1, w1, d1, j_new, lag, au1, ap1, ends, s0, r0, s1, r1,
                    rates_known,
                ) = coarse_step(
                    par, lp, pos, vel, ang, spd, surface, i, h, dep[i], a_u0, a_phi0, j_lag,
                    lower_node, lower_old, f_t, f_w,
                )  # fmt: skip
                used = 4
                taken = (
                    rates_known
                    and not meets_break(
                        events, n_events, lost_hi, p0, p1, ang[0], sector, abs(w0) * dt
                    )
                    and factors_are_steady(lp, rows, w1 * dt, d1)
                    and v1 * v0 > 0.0
                    and w1 * w0 > 0.0
                    and far_from_switches(v1, au1, w1, ap1, d1, d_margin, h)
                )
                if taken:
                    taken = fill(
                        par, lp, rows, pos, vel, ang, spd, dep, wob, tob, i, coarse, h, a_u0,
                        a_phi0, u1, v1, p1, w1, au1, ap1, s0, r0, s1, r1, d_margin,
                    )  # fmt: skip
                if taken:
                    mem = remember(cst, mem, au1, ap1, d1, f_t, f_w, ends, True)
                    end = (u1, v1, p1, w1, d1, j_new, lag, au1, ap1)
                    motion = (stick, rest, ends, mem, j_lag, lower_node, lower_old)
                    return coarse, True, end, motion, coarse_state, used
            retry_at = i + coarse
        end, motion, used_fine = fine(
            par, lp, rows, phases, pos, vel, ang, spd, dep, surface, i, max_iterations, cst,
            motion,
        )  # fmt: skip
        return 1, False, end, motion, (retry_at, n_events, lost_hi), used + used_fine

    return prepare, take, _higher_order_commit(law, depth)


def _higher_order_commit(law, depth):
    """The commit of a higher-order coarse step (its stored steps inside written by its
    fill), recording the contact events of every stored step in the ring."""
    store, record_event = make_store(law, depth), breaks.record
    changes_sign_class = breaks.changes_sign_class

    @part
    def commit(par, lp, rows, phases, pos, vel, ang, spd, dep, wob, tob, flags, surface, events, i, stride, taken, end, motion, max_lag, early_stop, acc, before, consts, coarse_state):  # fmt: skip  # noqa: E501
        u1, v1, p1, w1, d1, j_new, lag, a_u, a_phi = end
        after_events = consts[6]
        retry_at, n_events, lost_hi = coarse_state
        dt = par[P_DT]
        u_prev, p_prev = pos[i], ang[i]
        for k in range(1, stride + 1):
            ik = i + k
            if k == stride:  # inside a coarse step, written by its fill
                pos[ik], vel[ik], ang[ik], spd[ik], dep[ik] = u1, v1, p1, w1, d1
                wob[ik], tob[ik] = reactions(par, ik * dt, u1, v1, p1, w1, a_u, a_phi)
            uk, pk = pos[ik], ang[ik]
            motion, max_lag, acc, before = store(
                par, lp, rows, phases, vel, spd, dep, flags, surface, ik, uk, pk, u_prev,
                p_prev, motion, j_new, lag, max_lag, early_stop, acc, before,
            )  # fmt: skip
            # the contact events (after the first only where coarse steps go on after them)
            if (n_events == 0 or after_events) and (
                flags[ik] != flags[ik - 1]
                or changes_sign_class(vel[ik - 1], vel[ik])
                or changes_sign_class(spd[ik - 1], spd[ik])
            ):
                n_events, lost_hi = record_event(events, n_events, lost_hi, p_prev, pk)
            u_prev, p_prev = uk, pk
        return motion, max_lag, acc, before, (retry_at, n_events, lost_hi)

    return commit
