"""The kernel: assembled at compile time from a law, an integrator and a formulation.

``kernel_for(law_parts, "linear_acceleration", "delay", key)`` returns a numba function

    simulate(par, opt, lp, rows, phases, pos, vel, ang, spd, dep, wob, tob, flags,
             surface, blocks, metrics) -> status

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

from . import contacts, delay, linear_acceleration, rk4, statistics, surface
from .layout import (
    DELAY_NOT_FOUND,
    F_LOOSE,
    F_REST,
    F_STICK,
    M_D0,
    M_EARLY_STOP,
    M_EVALUATIONS,
    M_MAX_LAG,
    M_STEPS,
    M_TIME,
    M_WINDOW,
    NONFINITE,
    O_CHECK,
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
FORMULATIONS = {module.NAME: module for module in (delay, surface)}


class KeyedCache(FunctionCache):
    """numba's cache of compiled functions, with an index key of our choosing."""

    def __init__(self, py_func, key: str):
        super().__init__(py_func)
        self._key = key

    def _index_key(self, sig, codegen):
        return (sig, codegen.magic_tuple(), self._key)


def _assemble(law, integrator, depth):
    """The kernel's Python function for the parts (law and depth are namespaces)."""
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
    start_watch, watch = statistics.start_watch, statistics.watch
    start_block, accumulate = statistics.start_block, statistics.accumulate
    store_block, settled = statistics.store_block, statistics.settled
    window_statistics, resolve = statistics.window_statistics, contacts.resolve

    def simulate(par, opt, lp, rows, phases, pos, vel, ang, spd, dep, wob, tob, flags, surface, blocks, metrics):  # fmt: skip  # noqa: E501
        """Integrate from the kicked uniform-drilling history; write histories and metrics.

        Arrays (float64 unless stated): ``par`` (layout.N_PAR,), ``opt`` int64
        (layout.N_OPT,), ``lp`` the law's constants, ``rows`` (7, K) its row table,
        ``phases`` (2, K) its phases, ``pos``/``vel``/``ang``/``spd``/``dep``/``wob``/``tob``
        (n_steps+1,) U, U̇, Φ, Φ̇, d, W, T, ``flags`` int8 (n_steps+1,), ``surface`` (M,),
        ``blocks`` (n_steps // check interval + 1, N_BLOCK) scratch of the settled-motion
        stop, ``metrics`` (N_METRICS,). Returns a status code.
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
        for i in range(n_steps):
            t1 = (i + 1) * dt
            u0_, v0_, p0_, w0_ = pos[i], vel[i], ang[i], spd[i]
            # ---- the integrator's step, then the contact laws at its end
            u1, v1, p1, w1, d1, j_new, lag, f_t, f_w, au1, ap1, branches, used, stops = step(
                par, lp, rows, phases, pos, vel, ang, spd, dep, surface, i, t1, j_lag,
                lower_node, lower_old, stick, rest, max_iterations, cst, mem,
            )  # fmt: skip
            evaluations += used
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

            # ---- commit step i+1
            pos[i + 1], vel[i + 1], ang[i + 1], spd[i + 1], dep[i + 1] = u1, v1, p1, w1, d1
            wob[i + 1], tob[i + 1] = reactions(par, t1, u1, v1, p1, w1, a_u, a_phi)
            flag = 0
            if stick:
                flag |= F_STICK
            if rest:
                flag |= F_REST
            if d1 <= 0.0:
                flag |= F_LOOSE
            flags[i + 1] = flag
            j_lag, lower_node, lower_old, max_lag = commit_depth(
                par, surface, p0_, u0_, p1, u1, j_new, lag, j_lag, lower_node, lower_old,
                max_lag,
            )  # fmt: skip
            advance(lp, rows, phases, p1 - p0_, dep[i])

            # ---- early stop: the perturbation has died out in both motions, or the
            # motion has settled; tested at the end of every check interval
            if early_stop:
                acc = accumulate(acc, w1, d1, v1, flag, before)
                before = flag
            to_block -= 1
            if to_block == 0:
                to_block = check
                watch_state, stop = watch(
                    watch_state, acc, omega0, d0, inv_omega0, inv_d0, par[P_EARLY_TOL]
                )
                if stop:
                    n_end = i + 1
                    window = EARLY_STOP_BLOCKS * check
                    metrics[M_EARLY_STOP] = 1.0
                    break
                store_block(blocks, block, acc)
                acc = start_block()
                block += 1
                if settle and block >= 2 * settle_half and i + 1 >= window:
                    left = max(1.0, (n_steps - i - 1) * inv_half_steps)
                    if settled(blocks, block, settle_half, left, par[P_SETTLE_TOL],
                               par[P_SETTLE_FRACTION_TOL]):  # fmt: skip
                        agreeing += 1
                    else:
                        agreeing = 0
                    if agreeing >= settle_checks:
                        n_end = i + 1
                        metrics[M_EARLY_STOP] = 2.0
                        break

        metrics[M_STEPS] = n_end
        metrics[M_WINDOW] = window * dt
        metrics[M_TIME] = n_end * dt
        metrics[M_MAX_LAG] = max_lag
        metrics[M_EVALUATIONS] = evaluations / max(n_end, 1)
        metrics[M_D0] = d0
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


def kernel_for(law_parts, integrator: str, formulation: str, law_key: str):
    """The compiled (or cached) kernel for one law, integrator and formulation.

    ``law_parts`` is the law's namespace of kernel functions, ``law_key`` names it (see
    ``BitRockLaw.kernel_key``). Kernels are built once per process and key.
    """
    key = (law_key, integrator, formulation, id(law_parts))
    if key in _KERNELS:
        return _KERNELS[key]
    integrator_module = INTEGRATORS[integrator]
    depth_module = FORMULATIONS[formulation]
    step_parts = integrator_module.make(law_parts, depth_module)
    py_func = _assemble(law_parts, step_parts, depth_module)
    digest = _parts_digest(law_parts)
    dispatcher = njit(error_model="numpy", _nrt=False, fastmath=CONTRACT)(py_func)
    dispatcher._cache = KeyedCache(py_func, f"{law_key}/{integrator}/{formulation}/{digest}")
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
