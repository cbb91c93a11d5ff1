"""The kernel: assembled at compile time from a law, an integrator and a formulation.

``kernel_for(law_parts, "linear_acceleration", "delay", key)`` returns a numba function

    simulate(par, opt, lp, rows, phases, pos, vel, ang, spd, dep, wob, tob, flags,
             surface, blocks, events, metrics) -> status

that integrates eqs. 7-8 from the kicked uniform-drilling history, writes the histories
(U, U̇, Φ, Φ̇, d, weight and torque on bit, flags) and the metrics into arrays its caller
allocated and returns a status code (``layout.py``; names in ``outputs.STATUSES``).
Validation, configuration and I/O live in ``solver.py``. The law's kernel functions
(``laws/``), the integrator (``linear_acceleration.py``, ``rk4.py``) and the depth-of-cut
formulation (``delay.py``, ``surface.py``) are closed over and inlined, so the step loop
has no branch on any of them, and only the chosen combination is compiled.

Compilation: the parts are inlined into the one compiled function (``inline="always"``),
so they are compiled with the kernel's flags whatever was compiled before. The helpers
that are not (``rk4``'s stage and ``statistics``' ``window_statistics`` and ``settled``)
state the kernel's flags themselves. Before, the delay formulation's Hermite
interpolants were separate functions without the flags, and the kernel linked whichever
version numba had compiled first: a process that had called them on their own computed
another oscillation at (2.934, 1.099), not one equal to rounding.
``tests/test_kernel_cache.py`` compares
two processes with empty caches, one compiling the helpers first. The kernel is compiled
without numba's reference-counted runtime (``_nrt=False``, a flag of numba's ``jit``
that is not part of its documented API): it allocates nothing, and with the runtime on,
every array handed to a helper in the step loop costs atomic reference-count updates. It
lets the compiler fuse a multiplication and an addition into one instruction with a
single rounding (``fastmath={"contract"}``, LLVM's ``contract`` flag, and none of the
other fast-math licences): that changes results by rounding only and took 10-15 % off
the improved law's step.

Caching: numba keys its cache of a closure by a pickle of the closed-over values, which
for compiled functions holds a fresh identifier in every process, so a closure would be
compiled anew in every process. The kernel's cache entry is keyed instead by the names
of its parts and a digest of the sources of the numerics, the laws and the table of
outputs (``KeyedCache``, ``PACKAGE_DIGEST``), so that it is found again by every process
on the machine, and never found after a change of any of those sources. The digest is
taken when this module is imported, just after the parts: a law's layout constants are
frozen into the compiled code, so code compiled from one version of the sources must
never be filed under the key of another.
"""

import hashlib
import math
import sys
import time
from pathlib import Path

from numba import njit
from numba.core.caching import FunctionCache
from numba.core.compiler_lock import global_compiler_lock

from . import breaks, contacts, delay, linear_acceleration, rk4, statistics, surface
from .layout import (
    DELAY_NOT_FOUND,
    F_LOOSE,
    F_REST,
    F_STICK,
    M_COARSE,
    M_D0,
    M_EARLY_STOP,
    M_EVALUATIONS,
    M_MAX_LAG,
    M_STEPS,
    M_TIME,
    M_WINDOW,
    NONFINITE,
    O_CHECK,
    O_COARSE,
    O_COARSE_AFTER_EVENTS,
    O_EARLY,
    O_MAX_ITER,
    O_SETTLE,
    O_SETTLE_CHECKS,
    O_SETTLE_HALF,
    O_STEPS,
    O_WINDOW,
    OK,
    OUT_OF_RANGE,
    P_AXIAL_KICK,
    P_BLADES,
    P_DT,
    P_EARLY_TOL,
    P_KA,
    P_KICK,
    P_OMEGA0,
    P_PHI0,
    P_SETTLE_FRACTION_TOL,
    P_SETTLE_TOL,
    P_V0,
    P_W0,
)
from .motion import accelerations, reactions
from .statistics import CONTRACT, EARLY_STOP_BLOCKS

INTEGRATORS = {module.NAME: module for module in (linear_acceleration, rk4)}
# a coarse step is taken only where the depth of cut stays above this share of d0
COARSE_DEPTH_MARGIN = 0.25
FORMULATIONS = {module.NAME: module for module in (delay, surface)}
# the methods of coarse steps: the integrator's own (None) or RK4's (rk4.make_coarse)
COARSE_METHODS = (None, linear_acceleration.NAME, rk4.NAME)


class KeyedCache(FunctionCache):
    """numba's cache of compiled functions, with an index key of our choosing."""

    def __init__(self, py_func, key: str):
        super().__init__(py_func)
        self._key = key

    def _index_key(self, sig, codegen):
        return (sig, codegen.magic_tuple(), self._key)


@njit(inline="always", error_model="numpy")
def blade_surface(u0, d0, u1, d1, blades, inv_h):
    """The surface the blade meets, n U − d, at a coarse step's start and its rate: linear
    in time over the step, the depth of cut inside is n U(τ) − that."""
    back0 = blades * u0 - d0
    return back0, (blades * u1 - d1 - back0) * inv_h


def _assemble(law, integrator, depth, coarse_steps=False, coarse_method=None):
    """The kernel's Python function for the parts (law and depth are namespaces), with
    coarse steps in smooth phases where ``coarse_steps`` is true: of the integrator's
    own method, or of ``coarse_method`` (a namespace of ``rk4.make_coarse``) where one
    is given."""
    switching, factors = law.switching, law.factors
    forces = contacts.make_forces(law)
    holding_limits, advance, start_phases = law.holding_limits, law.advance, law.start_phases
    start_depth, depth_of, commit_depth = depth.start, depth.depth, depth.commit
    implicit = integrator.IMPLICIT
    setup, start, step, remember = (
        integrator.setup,
        integrator.start,
        integrator.step,
        integrator.remember,
    )
    # a step-averaged law (the improved law's sawtooth) averages its chips over the angle
    # a step turns: a longer step of the integrator's would change its forces, so it
    # takes none. The higher-order coarse step (rk4.make_coarse) holds the law's factors
    # constant over the step, and is taken only where the law says they are
    # (factors_are_steady at every stored step): the sawtooth takes it where each of its
    # rows acts by its mean force. (Without coarse steps their code is not compiled: it costs steps
    # of dt 10 % of their time where it is, with opt[O_COARSE] at 1)
    higher_order = coarse_steps and integrator.COARSE and coarse_method is not None
    coarse_capable = coarse_steps and integrator.COARSE and (higher_order or not law.STEP_AVERAGED)
    factors_are_steady = law.factors_are_steady
    meets_break, record_event = breaks.meets_break, breaks.record
    changes_sign_class = breaks.changes_sign_class
    if higher_order:
        coarse_step, fill = coarse_method.coarse_step, coarse_method.fill
    setup_step, within, restart = integrator.setup_step, integrator.within, integrator.restart
    present_accelerations = integrator.present_accelerations
    far_from_switches, keeps_sign = contacts.far_from_switches, contacts.keeps_sign

    @njit(inline="always", error_model="numpy")
    def stays_in_contact(u0, v0, a0, a1, d0, u1, d1, blades, dt, coarse, inv_h, d_margin):
        """Whether the depth of cut a coarse step (of ``coarse`` steps of ``dt``, 1/h =
        ``inv_h``) fills in (``blade_surface``, with U the method's cubic) stays above
        ``d_margin`` at every stored step inside it."""
        back0, back_rate = blade_surface(u0, d0, u1, d1, blades, inv_h)
        jerk = (a1 - a0) * inv_h
        for k in range(1, coarse):
            tau = k * dt
            u, _, _ = within(u0, v0, a0, jerk, tau)
            if blades * u - (back0 + back_rate * tau) <= d_margin:
                return False
        return True

    start_watch, watch = statistics.start_watch, statistics.watch
    start_block, accumulate = statistics.start_block, statistics.accumulate
    store_block, settled = statistics.store_block, statistics.settled
    window_statistics, resolve = statistics.window_statistics, contacts.resolve
    in_contact = contacts.in_contact

    def simulate(par, opt, lp, rows, phases, pos, vel, ang, spd, dep, wob, tob, flags, surface, blocks, events, metrics):  # fmt: skip  # noqa: E501
        """Integrate from the kicked uniform-drilling history; write histories and metrics.

        Arrays (float64 unless stated): ``par`` (layout.N_PAR,), ``opt`` int64
        (layout.N_OPT,), ``lp`` the law's constants, ``rows`` (7, K) its row table,
        ``phases`` (3, K) its phases, ``pos``/``vel``/``ang``/``spd``/``dep``/``wob``/``tob``
        (n_steps+1,) U, U̇, Φ, Φ̇, d, W, T, ``flags`` int8 (n_steps+1,), ``surface`` (M,),
        ``blocks`` (n_steps // check interval + 1, N_BLOCK) scratch of the settled-motion
        stop, ``events`` (breaks.EVENT_FIELDS × breaks.EVENT_SLOTS,) scratch of the
        higher-order coarse steps, ``metrics`` (N_METRICS,). Returns a status code.
        """
        dt = par[P_DT]
        n_steps = opt[O_STEPS]
        max_iterations = opt[O_MAX_ITER]
        early_stop = opt[O_EARLY] != 0
        omega0 = par[P_OMEGA0]
        v0 = par[P_V0]
        d0 = 2.0 * math.pi * v0 / omega0
        inv_omega0 = 1.0 / omega0
        inv_d0 = 1.0 / d0
        u_range = 100.0 * par[P_W0] / par[P_KA] + 1000.0 * d0  # valid |U - V0 t| [m]
        blades = par[P_BLADES]
        cst = setup(par, lp)
        j_lag, lower_node, lower_old = start_depth(par, surface)
        start_phases(lp, rows, phases)

        # eqs. 21-22: U(0+) = 0, U̇(0+) = V0 (times axial_kick), Φ(0+) = Φ0, Φ̇(0+) = kick Ω0
        pos[0] = 0.0
        vel[0] = par[P_AXIAL_KICK] * v0
        ang[0] = par[P_PHI0]
        spd[0] = par[P_KICK] * omega0
        stick = False
        rest = False
        d_now, j_lag, lag, _, _, _ = depth_of(
            par, pos, vel, ang, spd, surface, 0, 0.0, pos[0], vel[0], ang[0], spd[0], dt,
            j_lag, lower_node, lower_old,
        )  # fmt: skip
        dep[0] = d_now
        flags[0] = 0
        f_t, f_w = factors(lp, rows, phases, 0.0, d_now)
        branches = switching(d_now, vel[0], spd[0], False, False)
        weight, torque = forces(par, lp, 0.0, pos[0], d_now, f_t, f_w, branches, False, False)
        a_u, a_phi = accelerations(
            par, 0.0, pos[0], vel[0], ang[0], spd[0], weight, torque, False, False
        )
        wob[0], tob[0] = reactions(par, 0.0, pos[0], vel[0], ang[0], spd[0], a_u, a_phi)
        mem = start(cst, a_u, a_phi, d_now, f_t, f_w, branches)

        status = OK
        n_end = n_steps
        window = opt[O_WINDOW]
        check = opt[O_CHECK]
        # both early stops read the statistics of each check interval (a block), which
        # the loop accumulates; the settled-motion stop (statistics.settled) keeps them
        watch_state = start_watch()
        settle = opt[O_SETTLE] != 0
        settle_half, settle_checks = opt[O_SETTLE_HALF], opt[O_SETTLE_CHECKS]
        to_block, block, agreeing = (check if early_stop else -1), 0, 0
        acc = start_block()
        before = 0  # the flags of the state before
        inv_half_steps = 1.0 / (settle_half * check)
        max_lag = 0.0
        evaluations = 0
        # coarse steps (opt[O_COARSE] stored steps each) where the motion is smooth: in
        # contact, neither stuck nor at rest, clear of every switch of the contact laws
        # at both ends; the steps inside are filled with the method's own interpolant.
        # ``mem_coarse`` is the predictor's memory of the coarse steps in a row
        coarse = opt[O_COARSE] if coarse_capable else 1
        h_coarse = coarse * dt
        cst_coarse = setup_step(par, lp, h_coarse)
        d_margin = COARSE_DEPTH_MARGIN * d0
        mem_coarse = mem
        in_a_row = False
        retry_at = 0
        coarse_stored = 0
        start_u, start_phi, back0, back_rate, jerk_u, jerk_phi = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        inv_h_coarse = 1.0 / h_coarse
        sector = 2.0 * math.pi / blades
        n_events = 0  # contact events recorded (breaks.record)
        lost_hi = -math.inf  # the largest angle of an event the ring has overwritten
        # higher-order coarse steps after the run's first contact event too (else only
        # before it: docs/model.md says why that is the default)
        after_events = opt[O_COARSE_AFTER_EVENTS] != 0
        i = 0
        while i < n_steps:
            u0_, v0_, p0_, w0_ = pos[i], vel[i], ang[i], spd[i]
            a_u0, a_phi0 = present_accelerations(mem)
            # one call of the step serves both lengths: a coarse attempt first where the
            # state allows one, then, if it is discarded, the step of dt
            attempt = (
                coarse > 1
                and (not higher_order or n_events == 0 or after_events)
                and i >= retry_at
                and not stick
                and not rest
                and i + coarse <= n_steps
                and (to_block < 0 or to_block >= coarse)
                and far_from_switches(v0_, a_u0, w0_, a_phi0, dep[i], d_margin, h_coarse)
            )
            taken = False  # a higher-order coarse step taken
            stride, t1 = 1, (i + 1) * dt
            if higher_order and attempt:
                if factors_are_steady(lp, rows, w0_ * dt, dep[i]):
                    f_tc, f_wc = factors(lp, rows, phases, w0_ * dt, dep[i])
                    t1 = (i + coarse) * dt
                    (
                        u1, v1, p1, w1, d1, j_new, lag, au1, ap1, branches, s0, r0, s1, r1,
                        rates_known,
                    ) = coarse_step(
                        par, lp, pos, vel, ang, spd, surface, i, h_coarse, dep[i], a_u0,
                        a_phi0, j_lag, lower_node, lower_old, f_tc, f_wc,
                    )  # fmt: skip
                    evaluations += 4
                    steady_end = factors_are_steady(lp, rows, w1 * dt, d1)
                    # not across the images of the kick and of the contact events the
                    # history holds, which would cost RK4 its order (breaks.py): steps of
                    # dt take them
                    taken = (
                        rates_known
                        and not meets_break(
                            events, n_events, lost_hi, p0_, p1, ang[0], sector, abs(w0_) * dt
                        )
                        and steady_end
                        and v1 * v0_ > 0.0
                        and w1 * w0_ > 0.0
                        and far_from_switches(v1, au1, w1, ap1, d1, d_margin, h_coarse)
                    )
                    if taken:
                        # the stored steps inside, written as they are checked
                        taken = fill(
                            par, lp, rows, pos, vel, ang, spd, dep, wob, tob, i, coarse,
                            h_coarse, a_u0, a_phi0, u1, v1, p1, w1, au1, ap1, s0, r0, s1, r1,
                            d_margin,
                        )  # fmt: skip
                    if taken:
                        f_t, f_w = f_tc, f_wc
                if not taken:
                    # discarded: the step of dt instead, and the next attempt not before
                    # a coarse step's length has passed
                    attempt = False
                    retry_at = i + coarse
            while not taken:
                if attempt:
                    if not in_a_row:
                        mem_coarse = restart(cst_coarse, mem, dep[i], branches)
                    stride, cst_now, mem_now = coarse, cst_coarse, mem_coarse
                else:
                    stride, cst_now, mem_now = 1, cst, mem
                t1 = (i + stride) * dt
                # ---- the integrator's step, then the contact laws at its end
                u1, v1, p1, w1, d1, j_new, lag, f_t, f_w, au1, ap1, branches, used, stops = step(
                    par, lp, rows, phases, pos, vel, ang, spd, dep, surface, i, t1, j_lag,
                    lower_node, lower_old, stick, rest, max_iterations, cst_now, mem_now, stride,
                )  # fmt: skip
                evaluations += used
                if not attempt:
                    break
                # kept where nothing switches inside: the velocities keep their signs,
                # the branches the step was solved with are those of its end, and the
                # depth of cut stays above the margin at every stored step inside
                if (
                    not stops
                    and used < max_iterations
                    and v1 * v0_ > 0.0
                    and w1 * w0_ > 0.0
                    and far_from_switches(v1, au1, w1, ap1, d1, d_margin, h_coarse)
                    and keeps_sign(v0_, a_u0, au1, h_coarse)
                    and keeps_sign(w0_, a_phi0, ap1, h_coarse)
                    and branches == switching(d1, v1, w1, False, False)
                    and stays_in_contact(
                        u0_,
                        v0_,
                        a_u0,
                        au1,
                        dep[i],
                        u1,
                        d1,
                        blades,
                        dt,
                        coarse,
                        inv_h_coarse,
                        d_margin,
                    )
                ):
                    break
                # discarded: the step of dt instead, and the next attempt not before
                # a coarse step's length has passed (a switch is near)
                attempt = False
                retry_at = i + coarse
            if taken:
                # a higher-order coarse step: clear of every switch, its stored steps
                # inside written by its fill; the fine steps after it start their
                # predictor afresh
                stride = coarse
                a_u, a_phi = au1, ap1
                mem = remember(cst, mem, a_u, a_phi, d1, f_t, f_w, branches, True)
                in_a_row = False
            elif attempt:
                # a coarse step: clear of every switch, so the contact logic has nothing
                # to settle; its end accelerations are the step's
                a_u, a_phi = au1, ap1
                mem_coarse = remember(
                    cst_coarse, mem_coarse, a_u, a_phi, d1, f_t, f_w, branches, False
                )
                start_u, start_phi = a_u0, a_phi0
                mem = remember(cst, mem, a_u, a_phi, d1, f_t, f_w, branches, True)
                in_a_row = True
            else:
                in_a_row = False
                limits = holding_limits(lp, d1, f_t, f_w)
                u1, v1, p1, w1, stick, rest, changed = resolve(
                    par,
                    limits,
                    t1,
                    u0_,
                    v0_,
                    p0_,
                    w0_,
                    u1,
                    v1,
                    p1,
                    w1,
                    d1,
                    stick,
                    rest,
                    stops,
                )
                # ---- the accelerations at the settled end of the step
                if changed or not implicit:
                    if changed:
                        d1, j_new, lag, _, _, _ = depth_of(
                            par, pos, vel, ang, spd, surface, i, t1, u1, v1, p1, w1, dt, j_lag,
                            lower_node, lower_old,
                        )  # fmt: skip
                        f_t, f_w = factors(lp, rows, phases, p1 - p0_, dep[i])
                    branches = switching(d1, v1, w1, stick, rest)
                    weight, torque = forces(par, lp, t1, u1, d1, f_t, f_w, branches, stick, rest)
                    a_u, a_phi = accelerations(par, t1, u1, v1, p1, w1, weight, torque, stick, rest)
                else:
                    a_u, a_phi = au1, ap1
                mem = remember(cst, mem, a_u, a_phi, d1, f_t, f_w, branches, changed)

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

            # ---- commit steps i+1 .. i+stride: inside a coarse step the method's
            # interpolant, and d with the surface the blade meets (U − d/n) linear in time
            if stride > 1 and not taken:
                back0, back_rate = blade_surface(u0_, dep[i], u1, d1, blades, inv_h_coarse)
                jerk_u = (a_u - start_u) * inv_h_coarse
                jerk_phi = (a_phi - start_phi) * inv_h_coarse
            u_prev, p_prev = u0_, p0_
            for k in range(1, stride + 1):
                ik = i + k
                if taken and k < stride:  # written by the fill
                    uk, vk, pk, wk, dk = pos[ik], vel[ik], ang[ik], spd[ik], dep[ik]
                else:
                    if k < stride:
                        tau = k * dt
                        tk = ik * dt
                        uk, vk, auk = within(u0_, v0_, start_u, jerk_u, tau)
                        pk, wk, apk = within(p0_, w0_, start_phi, jerk_phi, tau)
                        dk = blades * uk - (back0 + back_rate * tau)
                    else:
                        uk, vk, pk, wk, dk, auk, apk, tk = u1, v1, p1, w1, d1, a_u, a_phi, t1
                    pos[ik], vel[ik], ang[ik], spd[ik], dep[ik] = uk, vk, pk, wk, dk
                    wob[ik], tob[ik] = reactions(par, tk, uk, vk, pk, wk, auk, apk)
                flag = 0
                if stick:
                    flag |= F_STICK
                if rest:
                    flag |= F_REST
                if not in_contact(dk, rest):
                    flag |= F_LOOSE
                # a higher-order kernel records the contact events (after the first
                # only where its coarse steps go on after events)
                if (
                    higher_order
                    and (n_events == 0 or after_events)
                    and (
                        flag != flags[ik - 1]
                        or changes_sign_class(vel[ik - 1], vk)
                        or changes_sign_class(spd[ik - 1], wk)
                    )
                ):
                    n_events, lost_hi = record_event(events, n_events, lost_hi, p_prev, pk)
                flags[ik] = flag
                j_lag, lower_node, lower_old, max_lag = commit_depth(
                    par, surface, p_prev, u_prev, pk, uk, j_new, lag, j_lag, lower_node,
                    lower_old, max_lag,
                )  # fmt: skip
                advance(lp, rows, phases, pk - p_prev, dep[ik - 1])
                u_prev, p_prev = uk, pk
                if early_stop:
                    acc = accumulate(acc, wk, dk, vk, flag, before)
                    before = flag
                to_block -= 1
            if stride > 1:
                coarse_stored += stride
            i += stride

            # ---- early stop: the perturbation has died out in both motions, or the
            # motion has settled; tested at the end of every check interval (a coarse
            # step never crosses one)
            if to_block == 0:
                to_block = check
                watch_state, stop = watch(
                    watch_state, acc, omega0, d0, inv_omega0, inv_d0, par[P_EARLY_TOL]
                )
                if stop:
                    n_end = i
                    window = EARLY_STOP_BLOCKS * check
                    metrics[M_EARLY_STOP] = 1.0
                    break
                store_block(blocks, block, acc)
                acc = start_block()
                block += 1
                if settle and block >= 2 * settle_half and i >= window:
                    left = max(1.0, (n_steps - i) * inv_half_steps)
                    if settled(blocks, block, settle_half, left, par[P_SETTLE_TOL],
                               par[P_SETTLE_FRACTION_TOL]):  # fmt: skip
                        agreeing += 1
                    else:
                        agreeing = 0
                    if agreeing >= settle_checks:
                        n_end = i
                        metrics[M_EARLY_STOP] = 2.0
                        break

        metrics[M_STEPS] = n_end
        metrics[M_WINDOW] = window * dt
        metrics[M_TIME] = n_end * dt
        metrics[M_MAX_LAG] = max_lag
        metrics[M_EVALUATIONS] = evaluations / max(n_end, 1)
        metrics[M_D0] = d0
        metrics[M_COARSE] = coarse_stored / max(n_end, 1)
        if status == OK:
            window_statistics(par, window, n_end, pos, vel, spd, dep, flags, d0, metrics)
        return status

    return simulate


def _digest(paths) -> str:
    """SHA-256 of the files, each named by its folder and name, in that order."""
    digest = hashlib.sha256()
    for path in sorted(paths, key=lambda p: (p.parent.name, p.name)):
        digest.update(f"{path.parent.name}/{path.name}".encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


_PACKAGE = Path(__file__).resolve().parent.parent
_DIGESTED_FILES = [
    *_PACKAGE.glob("numerics/*.py"),
    *_PACKAGE.glob("laws/*.py"),
    _PACKAGE / "outputs.py",
]
# taken once, as this module is imported, right after the parts it assembles: the digest
# of the code this process compiles. Read again when a kernel is built, an edit of the
# sources in between would file this process's code under the key of the edited one
PACKAGE_DIGEST = _digest(_DIGESTED_FILES)
_DIGESTED = {path.resolve() for path in _DIGESTED_FILES}
_MODULE_DIGESTS: dict = {}  # the digest of a module outside those, taken at its first use


def _parts_digest(law_parts) -> str:
    """The package's digest, and that of every other module a law's functions come from.

    Functions that a law's functions call, rather than hold, are covered only if their
    module is one of the digested ones or holds one of the law's functions.
    """
    digests = []
    for value in vars(law_parts).values():
        module = sys.modules.get(getattr(getattr(value, "py_func", value), "__module__", ""))
        path = getattr(module, "__file__", None)
        if path and Path(path).resolve() not in _DIGESTED:
            resolved = Path(path).resolve()
            if resolved not in _MODULE_DIGESTS:
                _MODULE_DIGESTS[resolved] = _digest([resolved])
            digests.append(_MODULE_DIGESTS[resolved])
    return hashlib.sha256((PACKAGE_DIGEST + "".join(sorted(set(digests)))).encode()).hexdigest()


_KERNELS: dict = {}


def kernel_for(
    law_parts,
    integrator: str,
    formulation: str,
    law_key: str,
    coarse_steps: bool = False,
    coarse_method: str | None = None,
):
    """The compiled (or cached) kernel for one law, integrator and formulation, able to
    take coarse steps in smooth phases if ``coarse_steps`` (``solver.coarse_steps`` > 1),
    of the integrator's method or, with ``coarse_method = "rk4"``, of RK4
    (``solver.coarse_method``).

    ``law_parts`` is the law's namespace of kernel functions, ``law_key`` names it (see
    ``BitRockLaw.kernel_key``). Kernels are built once per process and key.
    """
    if coarse_method not in COARSE_METHODS:
        raise ValueError(f"coarse_method = {coarse_method!r}: one of {COARSE_METHODS}")
    higher_order = coarse_steps and coarse_method == rk4.NAME
    key = (law_key, integrator, formulation, coarse_steps, higher_order, id(law_parts))
    if key in _KERNELS:
        return _KERNELS[key]
    integrator_module = INTEGRATORS[integrator]
    depth_module = FORMULATIONS[formulation]
    step_parts = integrator_module.make(law_parts, depth_module)
    coarse_parts = rk4.make_coarse(law_parts, depth_module) if higher_order else None
    py_func = _assemble(law_parts, step_parts, depth_module, coarse_steps, coarse_parts)
    digest = _parts_digest(law_parts)
    dispatcher = njit(error_model="numpy", _nrt=False, fastmath=CONTRACT)(py_func)
    variant = ("/coarse-rk4" if higher_order else "/coarse") if coarse_steps else ""
    dispatcher._cache = KeyedCache(
        py_func, f"{law_key}/{integrator}/{formulation}{variant}/{digest}"
    )
    _KERNELS[key] = dispatcher
    return dispatcher


def compile_kernel(dispatcher, args, announce=None) -> tuple[float, bool]:
    """Load the kernel for the types of ``args`` from numba's cache, or compile it.

    ``announce(message)`` is called before a compilation, not before a load. Returns
    (seconds, whether it was compiled). The steps are those of numba's own
    ``Dispatcher.compile``, split so that a compilation can be announced.
    """
    start = time.perf_counter()
    signature = tuple(dispatcher.typeof_pyval(arg) for arg in args)
    with global_compiler_lock:
        if signature in dispatcher.overloads:
            return 0.0, False
        cached = dispatcher._cache.load_overload(signature, dispatcher.targetctx)
        if cached is not None:
            dispatcher.targetctx.insert_user_function(
                cached.entry_point, cached.fndesc, [cached.library]
            )
            dispatcher.add_overload(cached)
            return time.perf_counter() - start, False
        if announce is not None:
            announce("compiling the kernel for this configuration (first run only)")
        dispatcher.compile(signature)
    return time.perf_counter() - start, True
