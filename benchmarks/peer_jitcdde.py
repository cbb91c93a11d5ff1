"""Our kernel against a peer DDE solver, JiTCDDE, on the original model: accuracy and time.

What is measured, in one run:

* At a stable point (Table 2, parameter 1) both solvers integrate the same 20 s from the
  same kicked history. The reference is our kernel at a 16 times smaller step (it
  converges at second order). The error is the largest deviation of the rotation speed
  from the reference over samples every 10 ms, relative to the kick 0.1 Ω0. JiTCDDE's
  tolerance is lowered along a ladder until its error is no larger than our kernel's
  at the default step; at that tolerance both are timed (best of ``ROUNDS`` interleaved
  rounds, each running both once, so that the host's drift moves both alike; our
  kernel after a warm-up run, JiTCDDE without its one-off C compilation, which is
  reported on its own). The result is the ratio of JiTCDDE's time to ours, with both
  integrating to the end in one call and keeping the whole solution (our arrays, its
  anchors); the peer's time with a Python call per 10 ms sample, as its documentation
  samples a solution, is reported beside it.
* The same at an oscillating point (Table 2, parameter 3), where the vibration grows from
  the kick over the 20 s and the bit comes to axial rest, which the peer smooths into a
  creep; if no tolerance of the ladder reaches the kernel's error there, the finest is
  timed and ``meets_kernel_error`` is false.
* The stable point again with our kernel's coarse steps (``solver.coarse_steps`` of 4 and
  8 dt, ``COARSE_STEPS``), which cover that smooth run whole: a longer step, a larger
  error, and JiTCDDE at that error (``stable_coarse_steps``).
* The stable point again with the maps' method and higher-order coarse steps in smooth
  phases (``solver.coarse_method = rk4``, ``solver.coarse_steps`` of 4 and 8 dt,
  ``HIGHER_ORDER_COARSE_STEPS``), in both formulations: a method the maps can use, the
  fine step at every event. Each against the same method at 1/16 ms without coarse steps,
  JiTCDDE along the fine ladder (``stable_higher_order_coarse_steps``).
* The stable point again with the kernel's RK4 step (``solver.integrator = rk4``) at
  5 ms, which that smooth run allows (``HIGHER_ORDER``, in both depth-of-cut
  formulations), each against the same method at 1/16 ms, and JiTCDDE along a ladder
  continued to finer tolerances (``stable_higher_order``); in the delay formulation also
  at three stable points beside it (``NEIGHBOUR_POINTS``), where the stationary delay
  falls 0.25, 0.5 and 0.75 of a step past a whole number of steps (at the stable point
  it is 15.0004 steps), since the step's error was found to vary from point to point;
  the worst case's ratio, where JiTCDDE reaches the kernel's error at every point, is
  ``stable_higher_order_delay_worst_ratio``. The maps do not use this step: at a stick,
  a rest or a loss of contact it is not resolved at 5 ms, and at ω0 = 12 the delay,
  45.9 ms, is less than the 10 steps of 5 ms the sweep asks for.
* A work-precision diagram of the stable point (``work_precision``, drawn to
  ``peer_work_precision.png`` beside the results file when the results are written):
  each of the kernel's methods at a few steps and JiTCDDE at every tolerance of the fine
  ladder, all against one reference (RK4, delay formulation, 1/16 ms), every entry timed
  once in each of ``ROUNDS`` rounds (best of them).
* At a stick-slip point JiTCDDE runs with the same settings under a wall-clock budget,
  and the benchmark reports how far it gets and what motion it shows, next to our
  kernel's label and speeds; when the two solutions part, and when each parts from
  itself at a finer step or tolerance; and, continued to twice the duration, whether
  the delay equation survives t − τ reaching a stretch where the bit nearly stood.

How the peer's model differs from the kernel's (the equations are otherwise the same,
with the kernel's own parameters from ``Simulator._pack``):

* Switches are smoothed, as JiTCDDE's documentation advises for discontinuous right-hand
  sides: every Heaviside factor is H(x) ≈ (1 + tanh(x/ε))/2 and sgn(x) ≈ tanh(x/ε), with
  x the depth of cut, rotation speed or axial velocity relative to its stationary value
  (d0, Ω0, V0) and ε = ``SHARPNESS``. The kernel's set-valued stick and rest laws cannot
  be written this way: smoothed, a stuck bit creeps instead (with speeds of order εΩ0,
  even backwards, because the smoothed cutting torque is half on at Φ̇ = 0).
* The delay is a state variable instead of a root search on the stored history:
  differentiating Φ(t) − Φ(t − τ) = 2π/n gives τ̇ = 1 − Φ̇(t)/Φ̇(t − τ), with
  τ(0) = 2π/(nΩ0). It is singular where Φ̇(t − τ) = 0 (the angle one blade sector ago was
  passed at rest), and the constraint itself is only kept to the integration error, so
  its drift is reported.
* The state is scaled to the stationary motion: (U − V0 t)/d0, U̇/V0 − 1, Φ − Φ0 − Ω0 t,
  Φ̇/Ω0 − 1 and τ/τ0 − 1. Uniform drilling is then the zero state, the history before
  t = 0 is exactly constant, and one absolute tolerance means the same relative accuracy
  in every component (JiTCDDE's error test is a maximum over components).
* Initial discontinuity: the kick Φ̇(0+) = 1.1 Ω0 is applied with JiTCDDE's ``jump``
  (ending at t = 0, width ``KICK_WIDTH_S``), which also sets the derivative of the last
  anchor from the equations, as ``adjust_diff`` would. The jump spreads the kick over
  [−width, 0], a history the kernel does not have (its Φ̇ jumps at t = 0); at 1 µs that
  set JiTCDDE's error at its finest tolerances (``kick_width_check`` compares the
  widths ``KICK_WIDTHS_S`` at the finest tolerance), at 0.01 µs it does not.
  ``step_on_discontinuities`` is not available for state-dependent delays; the
  propagated discontinuities (where t − τ crosses 0) are left to the step-size control.
"""

import math
import os
import signal
import sys
import tempfile
import time
import warnings
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import symengine
from jitcdde import UnsuccessfulIntegration, jitcdde, t, y
from report import best_of, cpu_times, steal_share, write_section

from drillsweep.laws import original
from drillsweep.numerics import layout as kernel
from drillsweep.outputs import STATUS_NAMES
from drillsweep.solver import Simulator, SolverOptions

STABLE_POINT = (7.336, 0.6416)  # Table 2, parameter 1 (ω0, ν)
# Our kernel sticks (and bounces) here within 20 s. No point labelled plain stick_slip
# within 20 s was found (those of the default 60 s map stay stuck through the window).
STICK_POINT = (0.5, 0.7)
# Table 2, parameter 3: linearly unstable, oscillating; over the first 20 s the vibration
# grows from the kick, and the bit comes to axial rest, which the peer's smoothed H(U̇)
# turns into a creep
OSCILLATING_POINT = (2.934, 1.099)
DURATION_S = 20.0
WINDOW_S = 10.0
SAMPLE_S = 0.01  # the two solvers are compared at these times
REFINEMENT = 16  # reference step = default step / REFINEMENT
REPEATS = 5
ROUNDS = 31  # interleaved rounds of the timings at equal accuracy (best of each)
COARSE_STEPS = (4, 8)  # the kernel's coarse steps at the stable point, in dt
DEFAULT_METHOD = (SolverOptions.integrator, SolverOptions.depth_of_cut)  # the maps' method
DEFAULT_COARSE_METHOD = SolverOptions.coarse_method
# the maps' method with higher-order coarse steps (solver.coarse_method = rk4) of these
# lengths in dt, at the stable point, in each formulation
HIGHER_ORDER_COARSE_STEPS = (4, 8)
# the kernel's RK4 step where the motion is smooth throughout: (integrator, formulation,
# dt [s], (ω0, ν)); 5 ms resolves the stable point's delay t_n0 = 75.0 ms by 15.0 steps.
# Beside it (same ν) the delay is 15.25, 15.5 and 15.75 steps of 5 ms
HIGHER_ORDER_DT = 5e-3
NEIGHBOUR_POINTS = ((7.2158, 0.6416), (7.0996, 0.6416), (6.9867, 0.6416))
HIGHER_ORDER = (
    ("rk4", "surface", HIGHER_ORDER_DT, STABLE_POINT),
    ("rk4", "delay", HIGHER_ORDER_DT, STABLE_POINT),
    *(("rk4", "delay", HIGHER_ORDER_DT, point) for point in NEIGHBOUR_POINTS),
)
KICK_WIDTHS_S = (1e-6, 1e-7, 1e-8)  # the peer's kick widths compared at its finest tolerance
COARSE_PEER_KEYS = ("tolerance_1", "meets_kernel_error", "error_relative_to_kick",
                    "accepted_steps", "seconds_per_simulation")  # fmt: skip
SHARPNESS = 1e-3  # ε of the smoothed switches, relative to d0, Ω0 and V0
KICK_WIDTH_S = 1e-8  # the kick is a jump over this interval [s], ending at t = 0
TOLERANCES = (1e-4, 3e-5, 1e-5, 3e-6, 1e-6, 3e-7, 1e-7, 3e-8, 1e-8)  # atol = rtol ladder
FINE_TOLERANCES = (*TOLERANCES, 3e-9, 1e-9, 3e-10, 1e-10)  # against the kernel's RK4 step
# the work-precision diagram of the stable point: the kernel's methods at these steps [s]
WORK_PRECISION_STEPS = {
    ("linear_acceleration", "surface"): (1e-3, 2e-3, 5e-3),
    ("linear_acceleration", "delay"): (1e-3, 2e-3, 5e-3),
    ("rk4", "surface"): (1e-3, 2.5e-3, 5e-3),
    ("rk4", "delay"): (1e-3, 2.5e-3, 5e-3),
}
WORK_PRECISION_REFERENCE = ("rk4", "delay")  # at the default step / REFINEMENT
FIGURE_NAME = "peer_work_precision.png"  # written beside the results file
STICK_BUDGET_S = 25.0  # wall-clock budget of each peer run at the stick-slip point
# |x| above this many smoothing widths: tanh(|x|/ε) rounds to exactly 1 in double precision
SATURATED_WIDTHS = 19.1

N_STATE = 5
PARAMETERS = (
    "mass",
    "inertia",
    "axial_damping",
    "torsional_damping",
    "axial_stiffness",
    "torsional_stiffness",
    "weight_static",
    "friction_weight",
    "friction_torque",
    "cutting_weight_per_depth",
    "cutting_torque_per_depth",
    "feed_velocity",
    "rotation_speed",
    "twist_offset",
    "depth_of_cut",
    "delay",
    "blades",
    "sharpness",
)


class BudgetExceeded(Exception):
    """Raised from a timer signal when the peer runs past its wall-clock budget."""


@contextmanager
def _working_directory(path):
    """Compile elsewhere: setuptools would otherwise read the project's pyproject.toml."""
    previous = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(previous)


@contextmanager
def _alarm(seconds):
    """Raise BudgetExceeded after ``seconds`` of wall time (None: no limit).

    JiTCDDE's step loop runs in Python, so the exception arrives between two steps.
    """
    if seconds is None:
        yield
        return

    def handler(signum, frame):
        raise BudgetExceeded

    previous = signal.signal(signal.SIGALRM, handler)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


def _equations():
    """Right-hand side of eqs. 7-8 and of the delay, in the scaled state, with symbols.

    State: y0 = (U − V0 t)/d0, y1 = U̇/V0 − 1, y2 = Φ − Φ0 − Ω0 t, y3 = Φ̇/Ω0 − 1,
    y4 = τ/τ0 − 1. With d0 = n V0 τ0 the depth of cut relative to d0 is
    d/d0 = n (y0(t) − y0(t − τ)) + 1 + y4, and the branch factors follow the kernel's
    ``_branches`` in smooth motion: cutting torque and weight H(d) H(Φ̇), friction
    torque H(d) H(U̇) sgn(Φ̇), friction weight H(d) H(U̇).
    """
    p = {name: symengine.Symbol(name) for name in PARAMETERS}
    width = p["sharpness"]

    def step(x):
        return (1 + symengine.tanh(x / width)) / 2

    def sign(x):
        return symengine.tanh(x / width)

    lagged = t - p["delay"] * (1 + y(4))
    depth = p["blades"] * (y(0) - y(0, lagged)) + 1 + y(4)  # d / d0
    speed = 1 + y(3)  # Φ̇ / Ω0
    velocity = 1 + y(1)  # U̇ / V0
    contact = step(depth)
    cutting = contact * step(speed)
    friction_torque = contact * step(velocity) * sign(speed)
    friction_weight = contact * step(velocity)

    torque = (
        -p["torsional_damping"] * p["rotation_speed"] * speed
        - p["torsional_stiffness"] * (p["twist_offset"] + y(2))
        - cutting * p["cutting_torque_per_depth"] * p["depth_of_cut"] * depth
        - friction_torque * p["friction_torque"]
    )
    force = (
        p["weight_static"]
        - p["axial_damping"] * p["feed_velocity"] * velocity
        - p["axial_stiffness"] * p["depth_of_cut"] * y(0)
        - cutting * p["cutting_weight_per_depth"] * p["depth_of_cut"] * depth
        - friction_weight * p["friction_weight"]
    )
    rhs = [
        p["feed_velocity"] / p["depth_of_cut"] * y(1),
        force / (p["mass"] * p["feed_velocity"]),
        p["rotation_speed"] * y(3),
        torque / (p["inertia"] * p["rotation_speed"]),
        # τ̇ = 1 − Φ̇(t)/Φ̇(t − τ), divided by τ0 for the scaled delay
        (1 - speed / (1 + y(3, lagged))) / p["delay"],
    ]
    return rhs, [p[name] for name in PARAMETERS]


def _parameter_values(sim, point):
    """The peer's parameter values at ``point`` (order of PARAMETERS) and the kernel's ``par``."""
    par = sim._pack(*point)[0]
    lp = sim._law_par  # the original law's constants (laws/original.py)
    n = par[kernel.P_BLADES]
    omega0, v0 = par[kernel.P_OMEGA0], par[kernel.P_V0]
    values = [
        par[kernel.P_MASS],
        par[kernel.P_INERTIA],
        par[kernel.P_CA],
        par[kernel.P_CT],
        par[kernel.P_KA],
        par[kernel.P_KT],
        par[kernel.P_W0],
        lp[original.L_WF],
        lp[original.L_TF],
        lp[original.L_KW],
        lp[original.L_KTC],
        v0,
        omega0,
        par[kernel.P_PHI0],
        2.0 * math.pi * v0 / omega0,  # d0 = n V0 τ0
        2.0 * math.pi / (n * omega0),  # τ0
        n,
        SHARPNESS,
    ]
    return values, par


class Peer:
    """JiTCDDE integrator for the scaled model, compiled once for every point."""

    def __init__(self):
        rhs, symbols = _equations()
        # JiTCDDE drops anchors older than max_delay. With max_delay longer than any run
        # (the longest is twice DURATION_S) nothing is dropped, so a delay of any length
        # is looked up correctly: before the first anchor (t = −1 s) the constant history
        # is extrapolated exactly
        self.dde = jitcdde(
            rhs, n=N_STATE, control_pars=symbols, max_delay=2.0 * DURATION_S + 1.0, verbose=False
        )
        with tempfile.TemporaryDirectory() as scratch, _working_directory(scratch):
            start = time.perf_counter()
            self.dde.compile_C(simplify=False)
            self.compile_seconds = time.perf_counter() - start
        self.accepted = 0
        self.rejected = 0

    def _count_steps(self, on):
        """Count accepted and rejected steps by wrapping the integrator's step attempt."""
        if not on:
            self.dde.__dict__.pop("try_single_step", None)
            return
        attempt = type(self.dde).try_single_step.__get__(self.dde)

        def counted(length):
            accepted = attempt(length)
            if accepted:
                self.accepted += 1
            else:
                self.rejected += 1
            return accepted

        self.accepted = self.rejected = 0
        self.dde.try_single_step = counted

    def simulate(
        self,
        values,
        par,
        tolerance,
        *,
        duration=DURATION_S,
        sampled=True,
        budget_s=None,
        count=False,
        kick_width=KICK_WIDTH_S,
    ):
        """Integrate from the kicked history until ``duration``.

        Returns (times, states, stop reason or None, (time reached, state there)):
        rows of the scaled state every SAMPLE_S (only at the start and end if not
        ``sampled``; the steps are the same either way). The run stops early at a
        non-finite state, an exception or the wall-clock budget.
        """
        dde = self.dde
        self._count_steps(count)
        dde.purge_past()
        dde.constant_past(np.zeros(N_STATE), time=0.0)  # uniform drilling for t < 0
        dde.set_parameters(values)
        dde.set_integration_parameters(atol=tolerance, rtol=tolerance, first_step=1e-3)
        kick = np.zeros(N_STATE)
        kick[1] = par[kernel.P_AXIAL_KICK] - 1.0
        kick[3] = par[kernel.P_KICK] - 1.0
        # the kick as a jump over [−width, 0]: the anchor at t = 0 gets the kicked state
        # and the derivative the equations give there
        dde.jump(kick, 0.0, kick_width, forward=False)

        n_samples = int(round(duration / SAMPLE_S)) if sampled else 1
        times = np.linspace(0.0, duration, n_samples + 1)
        states = np.full((n_samples + 1, N_STATE), np.nan)
        states[0] = kick
        reason = None
        reached = 0
        deadline = None if budget_s is None else time.perf_counter() + budget_s
        with warnings.catch_warnings():
            # a step may end beyond several sample times; the state there is the step's
            # cubic Hermite interpolant (what JiTCDDE also uses for delayed values)
            warnings.simplefilter("ignore", UserWarning)
            try:
                with _alarm(None if budget_s is None else budget_s + 1.0):
                    for k in range(1, n_samples + 1):
                        states[k] = dde.integrate(times[k])
                        reached = k
                        if not np.all(np.isfinite(states[k])):
                            reason = f"non-finite state at t = {times[k]:.2f} s"
                            break
                        if deadline is not None and time.perf_counter() > deadline:
                            reason = f"wall-clock budget of {budget_s:.0f} s used up"
                            break
            except BudgetExceeded:
                reason = f"wall-clock budget of {budget_s:.0f} s used up (inside a sample)"
            except UnsuccessfulIntegration as error:
                # keep the diagnosis (tolerances, min_step), drop the list of usual causes
                lines = [line.strip(" :") for line in str(error).splitlines() if line.strip()]
                cut = next((i for i, line in enumerate(lines) if "likely" in line), len(lines))
                reason = "UnsuccessfulIntegration: " + "; ".join(lines[:cut])
            except Exception as error:  # any other failure is a result too
                reason = f"{type(error).__name__}: {error}"
        self._count_steps(False)
        end = (float(dde.DDE.get_t()), np.array(dde.DDE.get_current_state(), dtype=float))
        return times[: reached + 1], states[: reached + 1], reason, end

    def steps(self):
        """Times and scaled states of the accepted steps (the anchors from t = 0 on)."""
        anchors = self.dde.DDE.get_full_state()
        times = np.array([anchor[0] for anchor in anchors])
        states = np.array([anchor[1] for anchor in anchors])
        keep = times >= 0.0
        return times[keep], states[keep]

    def delayed_states(self, times, states, par):
        """Scaled state at t − τ for each sample, from the integrator's stored past."""
        spline = self.dde.get_state()
        return spline.get_state(times - _delay(par) * (1.0 + states[:, 4]))


def _delay(par):
    """Stationary delay τ0 = 2π/(nΩ0) [s]."""
    return 2.0 * math.pi / (par[kernel.P_BLADES] * par[kernel.P_OMEGA0])


def _peer_rung(peer, values, par, tolerance, reference_speed, kick_width=KICK_WIDTH_S):
    """JiTCDDE at one tolerance against the reference's rotation speed (samples every
    SAMPLE_S): its error relative to the kick and its steps, or the reason it failed."""
    omega0, kick = _speed_and_kick(par)
    peer_times, states, reason, _ = peer.simulate(
        values, par, tolerance, kick_width=kick_width, count=True
    )
    if reason is not None or len(peer_times) != len(reference_speed):
        return {"tolerance_1": tolerance, "failure": reason or "stopped before the end"}
    return {
        "tolerance_1": tolerance,
        "error_relative_to_kick": _error(omega0 * (1.0 + states[:, 3]), reference_speed, kick),
        "accepted_steps": peer.accepted,
        "rejected_steps": peer.rejected,
    }


def _speed_and_kick(par):
    """Ω0 and the size of the kick, (kick − 1) Ω0 [rad/s], from a point's kernel parameters."""
    omega0 = par[kernel.P_OMEGA0]
    return omega0, (par[kernel.P_KICK] - 1.0) * omega0


def _first_time(times, condition):
    """First sample time where ``condition`` holds, or None."""
    return round(float(times[np.argmax(condition)]), 6) if np.any(condition) else None


def _options(dt, coarse=1, method=DEFAULT_METHOD, coarse_method=DEFAULT_COARSE_METHOD):
    integrator, formulation = method
    return SolverOptions(
        dt=dt,
        duration=DURATION_S,
        window=WINDOW_S,
        early_stop=False,
        coarse_steps=coarse,
        coarse_method=coarse_method,
        integrator=integrator,
        depth_of_cut=formulation,
    )


def _kernel_run(point, dt, coarse=1, method=DEFAULT_METHOD, coarse_method=DEFAULT_COARSE_METHOD):
    """Our kernel at ``point`` with step ``dt`` (and coarse steps of ``coarse`` dt of
    ``coarse_method`` in smooth phases), ``method`` = (integrator, depth-of-cut
    formulation): (simulator, result, samples every SAMPLE_S)."""
    sim = Simulator(options=_options(dt, coarse, method, coarse_method))
    result = sim.run(*point)
    return sim, result, sim.trajectory(int(round(SAMPLE_S / dt)))


def _error(speed, reference, kick):
    """Largest deviation of the rotation speed from the reference, relative to the kick."""
    return float(np.max(np.abs(speed - reference)) / kick)


def _stable_point(
    peer,
    point=STABLE_POINT,
    coarse=1,
    method=DEFAULT_METHOD,
    dt=None,
    tolerances=TOLERANCES,
    coarse_method=DEFAULT_COARSE_METHOD,
):
    """Errors against the fine reference and times per simulation at ``point`` (the stable
    point, or the oscillating one), the kernel with ``method`` (integrator, formulation)
    at step ``dt`` (None: the default) with coarse steps of ``coarse`` dt of
    ``coarse_method``, JiTCDDE along ``tolerances``. The reference is the same method at
    the default step / REFINEMENT, without coarse steps."""
    fine = SolverOptions().dt / REFINEMENT
    dt = SolverOptions().dt if dt is None else dt
    # these runs also compile (or load) and warm up the kernel before it is timed
    _, _, reference = _kernel_run(point, fine, method=method)
    ours, _, samples = _kernel_run(point, dt, coarse, method, coarse_method)
    times, ref_speed = reference.time.values, reference.rotation_speed.values
    if not np.allclose(samples.time.values, times, atol=1e-9):
        raise RuntimeError("reference and kernel samples are not at the same times")
    values, par = _parameter_values(ours, point)
    omega0, kick = _speed_and_kick(par)
    kernel_error = _error(samples.rotation_speed.values, ref_speed, kick)

    # the loosest tolerance of the ladder whose error is no larger than the kernel's
    ladder = []
    chosen = None
    for tolerance in tolerances:
        rung = _peer_rung(peer, values, par, tolerance, ref_speed)
        ladder.append(rung)
        if rung.get("error_relative_to_kick", math.inf) <= kernel_error:
            chosen = tolerance
            break
    meets = chosen is not None
    if not meets:
        chosen = tolerances[-1]
    peer_times, states, _, _ = peer.simulate(values, par, chosen, count=True)
    accepted, rejected = peer.accepted, peer.rejected
    peer_error = _error(omega0 * (1.0 + states[:, 3]), ref_speed, kick)

    # checks of the peer's model on that run: how far every switch stays from its
    # smoothing band, and how well τ keeps Φ(t) − Φ(t − τ) = 2π/n
    past = peer.delayed_states(peer_times, states, par)
    depth = par[kernel.P_BLADES] * (states[:, 0] - past[:, 0]) + 1.0 + states[:, 4]
    margins = {
        "depth_of_cut": float(np.min(np.abs(depth))) / SHARPNESS,
        "rotation_speed": float(np.min(np.abs(1.0 + states[:, 3]))) / SHARPNESS,
        "axial_velocity": float(np.min(np.abs(1.0 + states[:, 1]))) / SHARPNESS,
    }
    sector = 2.0 * math.pi / par[kernel.P_BLADES]
    drift = states[:, 2] - past[:, 2] + sector * states[:, 4]  # Φ(t) − Φ(t − τ) − 2π/n

    # timed like the kernel: one call to the end, the whole solution kept (as anchors);
    # taking the 10 ms samples costs a Python call each, timed separately
    # in rounds, each timing the kernel and the peer once one after the other, so that the
    # ratio compares runs taken milliseconds apart (the host's speed moves over seconds)
    kernel_seconds, peer_seconds, sampled_seconds = math.inf, math.inf, math.inf
    round_ratios = []
    for _ in range(ROUNDS):
        kernel_round = best_of(lambda: ours.run(*point), 1)
        peer_round = best_of(lambda: peer.simulate(values, par, chosen, sampled=False), 1)
        kernel_seconds = min(kernel_seconds, kernel_round)
        peer_seconds = min(peer_seconds, peer_round)
        sampled_seconds = min(
            sampled_seconds, best_of(lambda: peer.simulate(values, par, chosen), 1)
        )
        round_ratios.append(peer_round / kernel_round)
    steps = int(round(DURATION_S / dt))
    return {
        "point_omega0_nu": point,
        "duration_s": DURATION_S,
        "sample_interval_s": SAMPLE_S,
        "reference_dt_s": fine,
        "kernel": {
            "integrator": method[0],
            "depth_of_cut": method[1],
            "dt_s": dt,
            "stationary_delay_s": _delay(par),
            "coarse_steps": coarse,
            "coarse_method": coarse_method,
            "error_relative_to_kick": kernel_error,
            "steps": steps,
            "seconds_per_simulation": kernel_seconds,
            "microseconds_per_step": kernel_seconds / steps * 1e6,
        },
        "jitcdde": {
            "tolerance_1": chosen,
            "meets_kernel_error": meets,
            "error_relative_to_kick": peer_error,
            "accepted_steps": accepted,
            "rejected_steps": rejected,
            "seconds_per_simulation": peer_seconds,
            "seconds_per_simulation_sampled_every_10ms": sampled_seconds,
            "microseconds_per_step": peer_seconds / (accepted + rejected) * 1e6,
            "switch_margin_smoothing_widths": margins,
            "smoothing_saturated": min(margins.values()) > SATURATED_WIDTHS,
            "delay_constraint_drift_max_rad": float(np.max(np.abs(drift))),
            "tolerance_ladder": ladder,
        },
        "time_ratio_jitcdde_to_kernel": peer_seconds / kernel_seconds,
        "time_ratio_jitcdde_to_kernel_median_of_rounds": float(np.median(round_ratios)),
        "time_ratio_jitcdde_to_kernel_of_each_round": round_ratios,
        "time_ratio_jitcdde_sampled_to_kernel": sampled_seconds / kernel_seconds,
    }


def _work_precision(peer, point=STABLE_POINT):
    """Error against one reference and time per simulation at ``point``, for each of the
    kernel's methods at the steps of ``WORK_PRECISION_STEPS`` and for JiTCDDE at every
    tolerance of ``FINE_TOLERANCES``.

    The reference is ``WORK_PRECISION_REFERENCE`` at the default step / REFINEMENT, for
    every entry alike, so that the curves can be read against one another. Every entry
    is timed once in each of ``ROUNDS`` rounds (best of them), as the ratios are, so
    that the host's drift moves every entry alike."""
    fine = SolverOptions().dt / REFINEMENT
    _, _, reference = _kernel_run(point, fine, method=WORK_PRECISION_REFERENCE)
    _, _, finer = _kernel_run(point, fine / 2, method=WORK_PRECISION_REFERENCE)
    times, ref_speed = reference.time.values, reference.rotation_speed.values
    ours, _, _ = _kernel_run(point, SolverOptions().dt)
    values, par = _parameter_values(ours, point)
    omega0, kick = _speed_and_kick(par)
    rows, runs = [], []
    for method, steps in WORK_PRECISION_STEPS.items():
        for dt in steps:
            sim, _, samples = _kernel_run(point, dt, method=method)
            if not np.allclose(samples.time.values, times, atol=1e-9):
                raise RuntimeError(f"{method} at dt {dt}: samples not at the reference's times")
            rows.append(
                {
                    "solver": "drillsweep",
                    "integrator": method[0],
                    "depth_of_cut": method[1],
                    "dt_s": dt,
                    "error_relative_to_kick": _error(
                        samples.rotation_speed.values, ref_speed, kick
                    ),
                }
            )
            runs.append(lambda sim=sim: sim.run(*point))
    for tolerance in FINE_TOLERANCES:
        rung = _peer_rung(peer, values, par, tolerance, ref_speed)
        rows.append({"solver": "jitcdde", **rung})
        runs.append(
            None
            if "failure" in rung
            else lambda tolerance=tolerance: peer.simulate(values, par, tolerance, sampled=False)
        )
    best = [math.inf] * len(rows)
    for _ in range(ROUNDS):
        for k, function in enumerate(runs):
            if function is not None:
                best[k] = min(best[k], best_of(function, 1))
    for row, seconds in zip(rows, best, strict=True):
        if math.isfinite(seconds):
            row["seconds_per_simulation"] = seconds
    return {
        "point_omega0_nu": point,
        "rounds": ROUNDS,
        "reference": {
            "integrator": WORK_PRECISION_REFERENCE[0],
            "depth_of_cut": WORK_PRECISION_REFERENCE[1],
            "dt_s": fine,
            "error_against_half_its_step_relative_to_kick": _error(
                finer.rotation_speed.values, ref_speed, kick
            ),
        },
        "kernel": [row for row in rows if row["solver"] == "drillsweep"],
        "jitcdde": [row for row in rows if row["solver"] == "jitcdde"],
    }


def plot_work_precision(diagram, path):
    """Time per simulation against error, the kernel's methods and JiTCDDE, to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4), constrained_layout=True)
    styles = {
        ("linear_acceleration", "surface"): ("tab:blue", "o", "-"),
        ("linear_acceleration", "delay"): ("tab:blue", "s", "--"),
        ("rk4", "surface"): ("tab:green", "o", "-"),
        ("rk4", "delay"): ("tab:green", "s", "--"),
    }
    for (integrator, formulation), (colour, marker, line) in styles.items():
        rows = [
            row
            for row in diagram["kernel"]
            if (row["integrator"], row["depth_of_cut"]) == (integrator, formulation)
        ]
        ax.plot(
            [row["error_relative_to_kick"] for row in rows],
            [row["seconds_per_simulation"] * 1e3 for row in rows],
            color=colour,
            marker=marker,
            linestyle=line,
            label=f"drillsweep {integrator.replace('_', ' ')}, {formulation}",
        )
        for row in rows:
            ax.annotate(
                f"{row['dt_s'] * 1e3:g} ms",
                (row["error_relative_to_kick"], row["seconds_per_simulation"] * 1e3),
                textcoords="offset points",
                # the two formulations of one method can coincide: their labels on
                # opposite sides
                xytext=(4, 3) if formulation == "surface" else (-4, -10),
                horizontalalignment="left" if formulation == "surface" else "right",
                fontsize=7,
                color=colour,
            )
    peer = [row for row in diagram["jitcdde"] if "failure" not in row]
    ax.plot(
        [row["error_relative_to_kick"] for row in peer],
        [row["seconds_per_simulation"] * 1e3 for row in peer],
        color="tab:red",
        marker="^",
        label=(
            f"JiTCDDE, tolerances {peer[0]['tolerance_1']:.0e} .. {peer[-1]['tolerance_1']:.0e}"
        ),
    )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ref = diagram["reference"]
    ax.set_xlabel(
        "largest error of the rotation speed / kick 0.1 Ω0 "
        f"(reference: {ref['integrator']}, {ref['depth_of_cut']}, {ref['dt_s'] * 1e3:g} ms)"
    )
    ax.set_ylabel("time per 20 s simulation [ms]")
    omega0, nu = diagram["point_omega0_nu"]
    ax.set_title(f"Work and precision at the stable point ω0 = {omega0}, ν = {nu}", fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    partial = path.with_name(path.stem + ".partial" + path.suffix)
    fig.savefig(partial, dpi=150)
    plt.close(fig)
    partial.replace(path)


def _peer_motion(times, states, par, end):
    """What the peer's motion shows, over its 10 ms samples (delayed values interpolated)."""
    omega0, v0 = par[kernel.P_OMEGA0], par[kernel.P_V0]
    speed = 1.0 + states[:, 3]  # Φ̇/Ω0
    delay = _delay(par) * (1.0 + states[:, 4])
    lagged = times - delay
    # the state at t − τ by linear interpolation between samples (10 ms apart; zero,
    # i.e. uniform drilling, before t = 0): enough to see where Φ̇(t − τ) nears zero,
    # where τ̇ = 1 − Φ̇(t)/Φ̇(t − τ) is singular
    speed_lagged = 1.0 + np.interp(lagged, times, states[:, 3], left=0.0)
    position_lagged = np.interp(lagged, times, states[:, 0], left=0.0)
    depth = par[kernel.P_BLADES] * (states[:, 0] - position_lagged) + 1.0 + states[:, 4]
    creeping = np.abs(speed) < 10.0 * SHARPNESS  # within ten smoothing widths of zero
    return {
        "rotation_speed_min_rad_per_s": float(np.min(speed)) * omega0,
        "rotation_speed_max_rad_per_s": float(np.max(speed)) * omega0,
        "backward_fraction_of_samples": float(np.mean(speed < 0.0)),
        "near_zero_speed_fraction_of_samples": float(np.mean(creeping)),
        "first_near_zero_speed_s": _first_time(times, creeping),
        "delayed_rotation_speed_min_rad_per_s": float(np.min(speed_lagged)) * omega0,
        "axial_velocity_min_m_per_s": float(np.min(1.0 + states[:, 1])) * v0,
        "off_bottom_fraction_of_samples": float(np.mean(depth < 0.0)),
        "delay_range_s": [float(np.min(delay)), float(np.max(delay))],
        "at_end": _delay_equation_at(end, times, states, par),
    }


def _step_statistics(times, states):
    """Where the peer spends its steps: inside the smoothing band of a switch or not."""
    band = SATURATED_WIDTHS * SHARPNESS  # tanh(x/ε) is not saturated for |x| below this
    ends = states[1:]
    return {
        "step_median_s": float(np.median(np.diff(times))),
        "steps_in_axial_velocity_band_fraction": float(np.mean(np.abs(1.0 + ends[:, 1]) < band)),
        "steps_in_rotation_speed_band_fraction": float(np.mean(np.abs(1.0 + ends[:, 3]) < band)),
    }


def _delay_equation_at(end, times, states, par):
    """Speeds and delay rate where the integrator stopped (τ̇ = 1 − Φ̇(t)/Φ̇(t − τ))."""
    end_time, end_state = end
    omega0 = par[kernel.P_OMEGA0]
    delay = _delay(par) * (1.0 + end_state[4])
    speed = 1.0 + end_state[3]
    lagged = 1.0 + np.interp(end_time - delay, times, states[:, 3], left=0.0)
    return {
        "time_s": end_time,
        "rotation_speed_rad_per_s": speed * omega0,
        "delay_s": delay,
        "delayed_rotation_speed_rad_per_s": lagged * omega0,
        "delay_rate_1": 1.0 - speed / lagged,
    }


def _stick_slip_point(peer, tolerance):
    """What each solver does at the stick-slip point over the same duration."""
    dt = SolverOptions().dt
    ours, result, samples = _kernel_run(STICK_POINT, dt)
    kernel_seconds = best_of(lambda: ours.run(*STICK_POINT), REPEATS)
    _, _, fine = _kernel_run(STICK_POINT, dt / REFINEMENT)
    values, par = _parameter_values(ours, STICK_POINT)
    omega0 = par[kernel.P_OMEGA0]
    times, speed = samples.time.values, samples.rotation_speed.values
    kernel_summary = {
        "label": result.label_name,
        "status": STATUS_NAMES[result.status],
        "seconds_per_simulation": kernel_seconds,
        "rotation_speed_min_rad_per_s": float(np.min(speed)),
        "rotation_speed_max_rad_per_s": float(np.max(speed)),
        "stuck_fraction_of_samples": float(np.mean(samples.stuck.values)),
        "first_stick_s": _first_time(times, samples.stuck.values),
        "first_axial_rest_s": _first_time(times, samples.resting.values),
        "first_off_bottom_s": _first_time(times, samples.off_bottom.values),
        "delay_max_s": float(result.as_dict()["max_delay"]),
    }

    peer_summary, peer_run = _peer_case(peer, values, par, tolerance, DURATION_S)
    # when the solutions part: each solver against itself at a finer setting, and the
    # two against each other (rotation speeds more than 1 % of Ω0 apart)
    _, finer_run = _peer_case(peer, values, par, tolerance / 10.0, DURATION_S)
    apart = 0.01 * omega0
    parting = {
        "kernel_dt_vs_dt_over_16": _first_time(
            times, np.abs(speed - fine.rotation_speed.values) > apart
        )
    }
    if peer_run is not None:
        peer_times, peer_speed = peer_run[0], omega0 * (1.0 + peer_run[1][:, 3])
        parting["jitcdde_vs_kernel_dt_over_16"] = _first_time(
            peer_times, np.abs(peer_speed - fine.rotation_speed.values[: len(peer_times)]) > apart
        )
        if finer_run is not None:
            n = min(len(peer_times), len(finer_run[0]))
            finer_speed = omega0 * (1.0 + finer_run[1][:n, 3])
            parting["jitcdde_tolerance_vs_tenth"] = _first_time(
                peer_times[:n], np.abs(peer_speed[:n] - finer_speed) > apart
            )
    # the same peer run continued past the comparison: does the delay equation survive
    # t − τ reaching a stretch where the bit (nearly) stood still?
    extended, _ = _peer_case(peer, values, par, tolerance, 2.0 * DURATION_S)
    return {
        "point_omega0_nu": STICK_POINT,
        "duration_s": DURATION_S,
        "jitcdde_tolerance_1": tolerance,
        "jitcdde_budget_per_run_s": STICK_BUDGET_S,
        "kernel": kernel_summary,
        "jitcdde": peer_summary,
        "speeds_part_by_1_percent_at_s": parting,
        "jitcdde_extended": extended,
    }


def _peer_case(peer, values, par, tolerance, duration):
    """One budgeted peer run at the stick-slip point: (summary, (times, states) or None)."""
    start = time.perf_counter()
    try:
        times, states, reason, end = peer.simulate(
            values, par, tolerance, duration=duration, budget_s=STICK_BUDGET_S, count=True
        )
        summary = {
            "duration_s": duration,
            "finished": reason is None,
            "stop_reason": reason,
            "simulated_s": end[0],
            "wall_seconds": time.perf_counter() - start,
            "accepted_steps": peer.accepted,
            "rejected_steps": peer.rejected,
            **_step_statistics(*peer.steps()),
            **_peer_motion(times, states, par, end),
        }
    except Exception as error:  # a failure outside the step loop is a result as well
        summary = {
            "duration_s": duration,
            "finished": False,
            "stop_reason": f"{type(error).__name__}: {error}",
            "wall_seconds": time.perf_counter() - start,
        }
        return summary, None
    return summary, (times, states)


def _kick_widths(peer, point=STABLE_POINT):
    """JiTCDDE's error at its finest tolerance for each of ``KICK_WIDTHS_S``, against the
    kernel's RK4 (delay formulation) at 1/16 ms: where the width, not the tolerance, sets it."""
    fine = SolverOptions().dt / REFINEMENT
    sim, _, reference = _kernel_run(point, fine, method=("rk4", "delay"))
    values, par = _parameter_values(sim, point)
    speed = reference.rotation_speed.values
    return [
        {"kick_width_s": width, **_peer_rung(peer, values, par, FINE_TOLERANCES[-1], speed, width)}
        for width in KICK_WIDTHS_S
    ]


def run() -> dict:
    cpu_before = cpu_times()
    peer = Peer()
    stable = _stable_point(peer)
    oscillating = _stable_point(peer, OSCILLATING_POINT)
    # the kernel with coarse steps (solver.coarse_steps) at the stable point, whose run
    # they cover whole: a longer step, a larger error, and JiTCDDE at that error
    coarse = {}
    for m in COARSE_STEPS:
        case = _stable_point(peer, coarse=m)
        coarse[str(m)] = {
            "kernel": case["kernel"],
            "jitcdde": {key: case["jitcdde"][key] for key in COARSE_PEER_KEYS},
            "time_ratio_jitcdde_to_kernel": case["time_ratio_jitcdde_to_kernel"],
        }
    # the maps' method with higher-order coarse steps in smooth phases (the fine step at
    # every event: a method the maps can use), against the method's fine reference
    higher_coarse = {}
    for formulation in ("surface", "delay"):
        for m in HIGHER_ORDER_COARSE_STEPS:
            case = _stable_point(
                peer,
                coarse=m,
                method=(DEFAULT_METHOD[0], formulation),
                tolerances=FINE_TOLERANCES,
                coarse_method="rk4",
            )
            higher_coarse[f"{formulation}/{m}"] = {
                "kernel": case["kernel"],
                "reference_dt_s": case["reference_dt_s"],
                "jitcdde": {key: case["jitcdde"][key] for key in COARSE_PEER_KEYS},
                "time_ratio_jitcdde_to_kernel": case["time_ratio_jitcdde_to_kernel"],
                "time_ratio_jitcdde_to_kernel_median_of_rounds": case[
                    "time_ratio_jitcdde_to_kernel_median_of_rounds"
                ],
            }
    # the kernel's RK4 at a step the smooth motion allows, each against the same method
    # at 1/16 ms, and JiTCDDE at that error (its ladder continued to finer tolerances)
    higher, delay_cases = {}, []
    for integrator, formulation, dt, point in HIGHER_ORDER:
        case = _stable_point(
            peer, point, method=(integrator, formulation), dt=dt, tolerances=FINE_TOLERANCES
        )
        entry = {
            "point_omega0_nu": point,
            "stationary_delay_over_dt": case["kernel"]["stationary_delay_s"] / dt,
            "kernel": case["kernel"],
            "reference_dt_s": case["reference_dt_s"],
            "jitcdde": {key: case["jitcdde"][key] for key in COARSE_PEER_KEYS},
            "jitcdde_tolerance_ladder": case["jitcdde"]["tolerance_ladder"],
            "time_ratio_jitcdde_to_kernel": case["time_ratio_jitcdde_to_kernel"],
            "time_ratio_jitcdde_to_kernel_median_of_rounds": case[
                "time_ratio_jitcdde_to_kernel_median_of_rounds"
            ],
        }
        higher[f"{integrator}/{formulation} at {point[0]:g}, {point[1]:g}"] = entry
        if formulation == "delay":
            delay_cases.append(entry)
    all_meet = all(case["jitcdde"]["meets_kernel_error"] for case in delay_cases)
    # a ratio at equal accuracy only where JiTCDDE reached the kernel's error everywhere
    worst_delay = (
        min(case["time_ratio_jitcdde_to_kernel"] for case in delay_cases) if all_meet else None
    )
    diagram = _work_precision(peer)
    stick = _stick_slip_point(peer, stable["jitcdde"]["tolerance_1"])
    return {
        "peer": "jitcdde",
        "jitcdde_compile_seconds": peer.compile_seconds,
        "smoothing_sharpness_1": SHARPNESS,
        "kick_width_s": KICK_WIDTH_S,
        "stable": stable,
        "oscillating": oscillating,
        "stable_coarse_steps": coarse,
        "stable_higher_order_coarse_steps": higher_coarse,
        "stable_higher_order": higher,
        "stable_higher_order_delay_worst_ratio": worst_delay,
        "stable_higher_order_delay_all_meet_kernel_error": all_meet,
        "kick_width_check": _kick_widths(peer),
        "cpu_steal_share": steal_share(cpu_before, cpu_times()),
        "work_precision": diagram,
        "stick_slip": stick,
    }


def _describe_peer(name, summary):
    status = "finished" if summary["finished"] else f"stopped ({summary['stop_reason']})"
    if "simulated_s" not in summary:
        print(f"  {name}: {status}")
        return
    low, high = summary["delay_range_s"]
    end = summary["at_end"]
    print(
        f"  {name}: {status}\n"
        f"    reached {summary['simulated_s']:.2f} s in {summary['wall_seconds']:.1f} s wall, "
        f"{summary['accepted_steps']} steps ({summary['rejected_steps']} rejected, median "
        f"{summary['step_median_s']:.2g} s; "
        f"{100 * summary['steps_in_axial_velocity_band_fraction']:.1f} % with U̇ and "
        f"{100 * summary['steps_in_rotation_speed_band_fraction']:.1f} % with Φ̇ in the "
        "smoothing band)\n"
        f"    speed {summary['rotation_speed_min_rad_per_s']:.3g} .. "
        f"{summary['rotation_speed_max_rad_per_s']:.3g} rad/s, backward "
        f"{100 * summary['backward_fraction_of_samples']:.1f} %, near zero "
        f"{100 * summary['near_zero_speed_fraction_of_samples']:.1f} % of samples "
        f"(first at {summary['first_near_zero_speed_s']} s)\n"
        f"    Φ̇(t − τ) min {summary['delayed_rotation_speed_min_rad_per_s']:.3g} rad/s, "
        f"τ {low:.3g} .. {high:.3g} s, off bottom "
        f"{100 * summary['off_bottom_fraction_of_samples']:.1f} % of samples\n"
        f"    at {end['time_s']:.3f} s: Φ̇ {end['rotation_speed_rad_per_s']:.3g} rad/s, "
        f"Φ̇(t − τ) {end['delayed_rotation_speed_rad_per_s']:.3g} rad/s, "
        f"τ {end['delay_s']:.3g} s, τ̇ {end['delay_rate_1']:.3g}"
    )


def _describe_smooth(name, case):
    """The table of one point where both solvers integrate at equal accuracy."""
    ours, peer = case["kernel"], case["jitcdde"]
    print(f"{name} point {case['point_omega0_nu']}, {case['duration_s']:.0f} s, error vs dt/16:")
    print(
        f"{'solver':10s} {'setting':>14s} {'error/kick':>11s} {'steps':>8s} "
        f"{'s/sim':>9s} {'µs/step':>8s}"
    )
    for solver, entry, setting, steps in (
        ("drillsweep", ours, f"dt {ours['dt_s']:.0e} s", ours["steps"]),
        ("jitcdde", peer, f"tol {peer['tolerance_1']:.0e}", peer["accepted_steps"]),
    ):
        print(
            f"{solver:10s} {setting:>14s} {entry['error_relative_to_kick']:11.2e} {steps:8d} "
            f"{entry['seconds_per_simulation']:9.4f} {entry['microseconds_per_step']:8.2f}"
        )
    print(
        f"time ratio jitcdde / drillsweep: {case['time_ratio_jitcdde_to_kernel']:.1f} "
        f"(jitcdde sampled every 10 ms: "
        f"{peer['seconds_per_simulation_sampled_every_10ms']:.4f} s, "
        f"ratio {case['time_ratio_jitcdde_sampled_to_kernel']:.1f}); "
        f"jitcdde meets the kernel's error: {peer['meets_kernel_error']}"
    )
    print(
        "  jitcdde tolerance → error/kick: "
        + ", ".join(
            f"{rung['tolerance_1']:.0e} → {rung.get('error_relative_to_kick', math.nan):.1e}"
            for rung in peer["tolerance_ladder"]
        )
    )
    margin = min(peer["switch_margin_smoothing_widths"].values())
    print(
        f"  smoothing: nearest switch {margin:.0f} widths away "
        f"(saturated: {peer['smoothing_saturated']}); "
        f"delay constraint drift {peer['delay_constraint_drift_max_rad']:.1e} rad"
    )


def main() -> None:
    results = run()
    stick = results["stick_slip"]
    print(f"JiTCDDE compile: {results['jitcdde_compile_seconds']:.1f} s (excluded)")
    _describe_smooth("stable", results["stable"])
    _describe_smooth("oscillating", results["oscillating"])
    for m, case in results["stable_coarse_steps"].items():
        print(
            f"stable point, kernel with coarse steps of {m} dt: error "
            f"{case['kernel']['error_relative_to_kick']:.2e} of the kick, "
            f"{case['kernel']['seconds_per_simulation'] * 1e3:.2f} ms; JiTCDDE at tolerance "
            f"{case['jitcdde']['tolerance_1']:g}: "
            f"{case['jitcdde']['seconds_per_simulation'] * 1e3:.2f} ms, "
            f"{case['time_ratio_jitcdde_to_kernel']:.1f}x"
        )
    for name, case in results["stable_higher_order_coarse_steps"].items():
        formulation, m = name.split("/")
        print(
            f"stable point, the maps' method with higher-order coarse steps of {m} dt "
            f"({formulation}): error {case['kernel']['error_relative_to_kick']:.2e} of the "
            f"kick, {case['kernel']['seconds_per_simulation'] * 1e3:.2f} ms; JiTCDDE at "
            f"tolerance {case['jitcdde']['tolerance_1']:g} (meets the error: "
            f"{case['jitcdde']['meets_kernel_error']}): "
            f"{case['jitcdde']['seconds_per_simulation'] * 1e3:.2f} ms, "
            f"{case['time_ratio_jitcdde_to_kernel']:.1f}x "
            f"(median of rounds {case['time_ratio_jitcdde_to_kernel_median_of_rounds']:.1f}x)"
        )
    for name, case in results["stable_higher_order"].items():
        ours, theirs = case["kernel"], case["jitcdde"]
        print(
            f"stable point, kernel {name} at dt {ours['dt_s'] * 1e3:g} ms: error "
            f"{ours['error_relative_to_kick']:.2e} of the kick (reference: the same at "
            f"{case['reference_dt_s'] * 1e3:g} ms), {ours['seconds_per_simulation'] * 1e3:.2f} "
            f"ms; JiTCDDE at tolerance {theirs['tolerance_1']:g}: error "
            f"{theirs['error_relative_to_kick']:.2e}, "
            f"{theirs['seconds_per_simulation'] * 1e3:.2f} ms, "
            f"{case['time_ratio_jitcdde_to_kernel']:.1f}x (meets the kernel's error: "
            f"{theirs['meets_kernel_error']})"
        )
    worst = results["stable_higher_order_delay_worst_ratio"]
    print(
        "RK4, delay formulation, at 5 ms: worst ratio over the stable points "
        + ("n/a (JiTCDDE missed the kernel's error)" if worst is None else f"{worst:.1f}x")
    )
    for row in results["kick_width_check"]:
        error = row.get("error_relative_to_kick")
        print(
            f"JiTCDDE's kick over {row['kick_width_s']:.0e} s at tolerance "
            f"{row['tolerance_1']:.0e}: "
            + (f"failed ({row['failure']})" if error is None else f"error {error:.2e} of the kick")
        )
    if results["cpu_steal_share"] is not None:
        print(f"CPU steal by the host during the run: {results['cpu_steal_share']:.1%}")
    diagram = results["work_precision"]
    print(
        "work-precision at the stable point (errors against "
        f"{diagram['reference']['integrator']}/{diagram['reference']['depth_of_cut']} at "
        f"{diagram['reference']['dt_s'] * 1e3:g} ms, itself within "
        f"{diagram['reference']['error_against_half_its_step_relative_to_kick']:.1e} of "
        "half its step):"
    )
    for row in diagram["kernel"]:
        print(
            f"  drillsweep {row['integrator']:>19s}/{row['depth_of_cut']:7s} "
            f"{row['dt_s'] * 1e3:5.2f} ms: error {row['error_relative_to_kick']:.2e}, "
            f"{row['seconds_per_simulation'] * 1e3:6.2f} ms"
        )
    for row in diagram["jitcdde"]:
        if "failure" in row:
            print(f"  jitcdde tolerance {row['tolerance_1']:.0e}: {row['failure']}")
            continue
        print(
            f"  jitcdde tolerance {row['tolerance_1']:.0e}: error "
            f"{row['error_relative_to_kick']:.2e}, {row['seconds_per_simulation'] * 1e3:6.2f} ms"
        )
    k = stick["kernel"]
    print(f"stick-slip point {stick['point_omega0_nu']}, {stick['duration_s']:.0f} s:")
    print(
        f"  drillsweep: {k['label']}, speed {k['rotation_speed_min_rad_per_s']:.3g} .. "
        f"{k['rotation_speed_max_rad_per_s']:.3g} rad/s, stuck "
        f"{100 * k['stuck_fraction_of_samples']:.1f} % of samples; first axial rest "
        f"{k['first_axial_rest_s']} s, off bottom {k['first_off_bottom_s']} s, stick "
        f"{k['first_stick_s']} s; τ max {k['delay_max_s']:.3g} s; "
        f"{k['seconds_per_simulation']:.4f} s per simulation"
    )
    _describe_peer("jitcdde", stick["jitcdde"])
    parting = stick["speeds_part_by_1_percent_at_s"]
    print(
        "  speeds part by 1 % Ω0 at: "
        + ", ".join(
            f"{name} {'never' if value is None else f'{value} s'}"
            for name, value in parting.items()
        )
    )
    _describe_peer(
        f"jitcdde to {stick['jitcdde_extended']['duration_s']:.0f} s", stick["jitcdde_extended"]
    )
    if len(sys.argv) > 1:
        write_section(sys.argv[1], "peer", results)
        figure = Path(sys.argv[1]).with_name(FIGURE_NAME)
        plot_work_precision(diagram, figure)
        print(f"figure: {figure}")


if __name__ == "__main__":
    main()
