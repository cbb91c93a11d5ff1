"""The kernel: assembled at compile time from a law, an integrator and a formulation.

``kernel_for(law_parts, "linear_acceleration", "delay", key)`` returns a numba function

    simulate(par, opt, lp, rows, phases, pos, vel, ang, spd, dep, wob, tob, flags,
             surface, blocks, events, scratch, metrics) -> status

that integrates eqs. 7-8 from the kicked uniform-drilling history, writes the histories
(U, U̇, Φ, Φ̇, d, weight and torque on bit, flags) and the metrics into arrays its caller
allocated and returns a status code (``layout.py``; names in ``outputs.STATUSES``).
Validation, configuration and I/O live in ``solver.py``.

The loop (``make_simulate``) reads as the algorithm: the start of the run (``begin``),
then step by step a step (``take``), the state's validity, the commit of the stored
steps it spans (``commit``) and, at the end of each check interval, the early stops
(``statistics.end_of_block``); at the end the metrics (``statistics.finish``). Which
steps a kernel takes, of dt only, with the integrator's own coarse steps or with RK4's
higher-order ones, is the choice of its ``take`` and ``commit`` (``steps.py``); the
law's kernel functions (``laws/``), the integrator (``linear_acceleration.py``,
``rk4.py``) and the depth-of-cut formulation (``delay.py``, ``surface.py``) are closed
over, so the loop has no branch on any of them, and only the chosen combination is
compiled. How the pieces are compiled and inlined: ``jit.py``; how the kernel is
cached: ``cache.py``.
"""

import math

import numpy as np

from . import cache, delay, linear_acceleration, rk4, steps, surface
from .jit import FIRST, NO, cold, kernel, leaf
from .layout import (
    DELAY_NOT_FOUND,
    NONFINITE,
    O_CHECK,
    O_EARLY,
    O_STEPS,
    O_WINDOW,
    OK,
    OUT_OF_RANGE,
    P_AXIAL_KICK,
    P_DT,
    P_KA,
    P_KICK,
    P_OMEGA0,
    P_PHI0,
    P_V0,
    P_W0,
)
from .motion import accelerations, reactions
from .statistics import end_of_block, finish, start_block, start_watch

INTEGRATORS = {module.NAME: module for module in (linear_acceleration, rk4)}
FORMULATIONS = {module.NAME: module for module in (delay, surface)}
# the methods of coarse steps: the integrator's own (None) or RK4's (rk4.make_coarse)
COARSE_METHODS = (None, linear_acceleration.NAME, rk4.NAME)


def make_begin(law, integrator, depth):
    """``begin``: the state at t = 0+ of eqs. 21-22 and its accelerations, written as the
    first stored step; returns the ``motion`` the first step starts from (``steps.py``)."""
    switching, factors, start_phases = law.switching, law.factors, law.start_phases
    forces = law.forces
    setup, start = integrator.setup, integrator.start
    start_depth, depth_of = depth.start, depth.depth

    @cold
    def begin(par, lp, rows, phases, pos, vel, ang, spd, dep, wob, tob, flags, surface):
        j_lag, lower_node, lower_old = start_depth(par, surface)
        start_phases(lp, rows, phases)
        # eqs. 21-22: U(0+) = 0, U̇(0+) = V0 (times axial_kick), Φ(0+) = Φ0, Φ̇(0+) = kick Ω0
        pos[0] = 0.0
        vel[0] = par[P_AXIAL_KICK] * par[P_V0]
        ang[0] = par[P_PHI0]
        spd[0] = par[P_KICK] * par[P_OMEGA0]
        u, v, p, w = pos[0], vel[0], ang[0], spd[0]
        d, j_lag, _, _, _, _ = depth_of(
            par, pos, vel, ang, spd, surface, FIRST, 0.0, u, v, p, w, par[P_DT], j_lag,
            lower_node, lower_old,
        )  # fmt: skip
        dep[0] = d
        flags[0] = 0
        f_t, f_w = factors(lp, rows, phases, 0.0, d)
        branches = switching(d, v, w, NO, NO)
        weight, torque = forces(par, lp, 0.0, u, d, f_t, f_w, branches, NO, NO)
        a_u, a_phi = accelerations(par, 0.0, u, v, p, w, weight, torque, NO, NO)
        wob[0], tob[0] = reactions(par, 0.0, u, v, p, w, a_u, a_phi)
        mem = start(setup(par, lp), a_u, a_phi, d, f_t, f_w, branches)
        return (NO, NO, branches, mem, j_lag, lower_node, lower_old)

    return begin


@leaf
def state_status(end, t1, omega0, v0, u_range):
    """The status of a step's end state: finite, in range, its delay found."""
    u1, v1, p1, w1, d1, j_new, _, _, _ = end
    # the sum is finite only if every term is, or overflows, far outside the range below
    if not math.isfinite(u1 + v1 + p1 + w1 + d1):
        return NONFINITE
    if abs(w1) > 1000.0 * omega0 or abs(u1 - v0 * t1) > u_range:
        return OUT_OF_RANGE
    if j_new < -10_000_000:
        return DELAY_NOT_FOUND
    return OK


def make_simulate(begin, prepare, take, commit):
    """The kernel's Python function: the loop over the pieces (module docstring)."""

    def simulate(par, opt, lp, rows, phases, pos, vel, ang, spd, dep, wob, tob, flags, surface, blocks, events, scratch, metrics):  # fmt: skip  # noqa: E501
        """Integrate from the kicked uniform-drilling history; write histories and metrics.

        Arrays (float64 unless stated): ``par`` (layout.N_PAR,), ``opt`` int64
        (layout.N_OPT,), ``lp`` the law's constants, ``rows`` (7, K) its row table,
        ``phases`` (3, K) its phases, ``pos``/``vel``/``ang``/``spd``/``dep``/``wob``/``tob``
        (n_steps+1,) U, U̇, Φ, Φ̇, d, W, T, ``flags`` int8 (n_steps+1,), ``surface`` (M,),
        ``blocks`` (n_steps // check interval + 1, N_BLOCK) scratch of the settled-motion
        stop, ``events`` (breaks.EVENT_FIELDS × breaks.EVENT_SLOTS,) scratch of the
        higher-order coarse steps, ``scratch`` (window + 1,) room for the window's
        percentiles, ``metrics`` (N_METRICS,). Returns a status code.
        """
        n_steps, early_stop, check = opt[O_STEPS], opt[O_EARLY] != 0, opt[O_CHECK]
        dt, omega0, v0 = par[P_DT], par[P_OMEGA0], par[P_V0]
        u_range = 100.0 * par[P_W0] / par[P_KA] + 1000.0 * (2.0 * np.pi * v0 / omega0)
        motion = begin(par, lp, rows, phases, pos, vel, ang, spd, dep, wob, tob, flags, surface)
        consts, coarse_state = prepare(par, opt, lp, motion[3])
        status, n_end, window = OK, n_steps, opt[O_WINDOW]
        # both early stops read the statistics of each check interval (a block). The
        # counters start at 0 * check, an int64 zero: a literal 0 would be typed apart
        # from the int64 values the loop gives them, and the pieces they are handed to
        # compiled twice
        watch_state, acc, block, agreeing = start_watch(), start_block(), 0 * check, 0 * check
        to_block = check if early_stop else -1
        before, max_lag, evaluations, coarse_stored = 0 * check, 0.0, 0 * check, 0 * check
        i = 0 * check
        while i < n_steps:
            stride, taken, end, motion, coarse_state, used = take(
                par, lp, rows, phases, pos, vel, ang, spd, dep, wob, tob, surface, events,
                i, n_steps, to_block, consts, motion, coarse_state,
            )  # fmt: skip
            evaluations += used
            status = state_status(end, (i + stride) * dt, omega0, v0, u_range)
            if status != OK:
                n_end = i
                break
            motion, max_lag, acc, before, coarse_state = commit(
                par, lp, rows, phases, pos, vel, ang, spd, dep, wob, tob, flags, surface,
                events, i, stride, taken, end, motion, max_lag, early_stop, acc, before,
                consts, coarse_state,
            )  # fmt: skip
            if stride > 1:
                coarse_stored += stride
            i += stride
            to_block -= stride
            # the early stops, at the end of every check interval (a coarse step never
            # crosses one)
            if to_block == 0:
                to_block = check
                stop, watch_state, acc, block, agreeing, window = end_of_block(
                    par, opt, blocks, metrics, i, n_steps, window, watch_state, acc, block,
                    agreeing,
                )  # fmt: skip
                if stop != 0:
                    n_end = i
                    break
        finish(par, window, n_end, status, max_lag, evaluations, coarse_stored, pos, vel,
               spd, dep, flags, scratch, metrics)  # fmt: skip
        return status

    return simulate


def _assemble(law, integrator, depth, coarse_steps=False, coarse_method=None):
    """The kernel's Python function for the parts (law and depth are namespaces), with
    coarse steps in smooth phases where ``coarse_steps`` is true: of the integrator's
    own method, or of ``coarse_method`` (a namespace of ``rk4.make_coarse``) where one
    is given.

    A step-averaged law (the improved law's sawtooth) averages its chips over the angle
    a step turns: a longer step of the integrator's would change its forces, so it
    takes none. The higher-order coarse step holds the law's factors constant over the
    step, and is taken only where the law says they are.
    """
    higher_order = coarse_steps and integrator.COARSE and coarse_method is not None
    own_coarse = coarse_steps and integrator.COARSE and not law.STEP_AVERAGED
    if higher_order:
        pieces = steps.make_higher_order_steps(law, integrator, depth, coarse_method)
    elif own_coarse:
        pieces = steps.make_coarse_steps(law, integrator, depth)
    else:
        pieces = steps.make_fine_steps_only(law, integrator, depth)
    return make_simulate(make_begin(law, integrator, depth), *pieces)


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

    ``law_parts`` is the law's kernel functions (``laws.base.LawParts``), ``law_key``
    names it (see ``BitRockLaw.kernel_key``). Kernels are built once per process and key.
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
    variant = ("/coarse-rk4" if higher_order else "/coarse") if coarse_steps else ""
    cache_key = f"{law_key}/{integrator}/{formulation}{variant}/{cache.parts_digest(law_parts)}"
    dispatcher = cache.attach(kernel(py_func, cache_key), cache_key)
    _KERNELS[key] = dispatcher
    return dispatcher
