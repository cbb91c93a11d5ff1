"""Python side of the kernel: options, validation, buffers, and the public ``simulate``.

``Simulator`` validates once, allocates the kernel's scratch arrays once and reuses
them for every point it runs, so a sweep stores no trajectory. ``simulate`` returns the
time series of one run as an ``xarray.Dataset``; ``simulate_point`` returns only the
label and the window metrics.
"""

import math
import os
import time
from dataclasses import asdict, dataclass, fields

import numpy as np
import xarray as xr

from . import labels
from .labels import classify
from .laws import LAWS, BitRockLaw, OriginalLaw, StationaryDrilling, law_option_names, make_law
from .numerics import breaks, layout
from .numerics import kernel as numerics_kernel
from .numerics.cache import compile_kernel
from .numerics.contacts import REST_TORQUES
from .numerics.kernel import kernel_for
from .numerics.statistics import EARLY_STOP_BLOCKS, MIN_BATCHES
from .outputs import (
    LABEL_NAMES,
    METRIC_NAMES,
    METRIC_UNITS,
    N_METRICS,
    OUT_OF_CONTACT,
    STATUS_NAMES,
)
from .parameters import DrillString
from .plane import check_plane_point, to_dimensional
from .validation import ParameterError, check_choice, check_integer, check_real

INTEGRATORS = tuple(numerics_kernel.INTEGRATORS)  # the parts the kernel is assembled from
DEPTH_FORMULATIONS = tuple(numerics_kernel.FORMULATIONS)
# the methods of coarse steps (the kernel also takes None for the integrator's own)
COARSE_METHODS = tuple(method for method in numerics_kernel.COARSE_METHODS if method)
# the readings of T_f H(U̇) in eq. 8 for a bit at axial rest (numerics/contacts.py)
SETTLE_BLOCKS_PER_WINDOW = 100  # check intervals per window at most, with settle_stop


@dataclass(frozen=True)
class SolverOptions:
    """Time stepping and classification settings (SI units)."""

    dt: float = 1e-3  # time step [s]
    duration: float = 60.0  # length of a run [s]
    window: float = 20.0  # evaluation window at the end of the run [s]
    integrator: str = "linear_acceleration"
    depth_of_cut: str = "surface"  # "surface" (bottom-hole surface) or "delay" (eqs. 4-6)
    rest_torque: str = "proportional"  # friction torque at axial rest: α T_f, or "full" T_f
    kick: float = 1.1  # Φ̇(0+) = kick Ω0 (eq. 22)
    axial_kick: float = 1.0  # U̇(0+) = axial_kick V0 (eq. 21 has 1)
    stationary_tolerance: float = 1e-3  # relative deviation below which a run is stationary
    bounce_tolerance: float = 1e-2  # clearance, relative to d0, that makes a loss of contact count
    decay_rate: float = labels.DECAY_RATE  # a resolved decay of the deviation [1/s] is stationary
    decay_ceiling: float = labels.DECAY_CEILING  # ... if below this relative deviation
    early_stop: bool = True  # stop once the perturbation has died out (label unchanged)
    early_stop_tolerance: float = 1e-4  # relative deviation that counts as died out
    check_interval: float = 1.0  # how often the early-stop test runs [s]
    # stop a motion that has settled (numerics/statistics.py): the halves of the last
    # window agree, extremes within settle_tolerance of their range (the drift continued
    # to the end of the run), means and time fractions within settle_fraction_tolerance,
    # at settle_checks checks in a row
    settle_stop: bool = True
    settle_tolerance: float = 0.01
    settle_fraction_tolerance: float = 0.03
    settle_checks: int = 3
    # stop a long run once its statistics are known well enough (numerics/statistics.py,
    # the runs of drillsweep/irregular.py): after statistics_transient, in batches of
    # statistics_batch [s], once the 95 % batch-means intervals of the stick, rest and
    # loss-of-contact fractions are within statistics_fraction_tolerance and that of the
    # mean rotation speed within statistics_relative_tolerance of its value, with
    # statistics_min_batches batches at least, and with
    # statistics_event_threshold > 0 once the stick and loss-of-contact fractions'
    # intervals lie wholly above or below it (0: they need not); needs early_stop (the
    # check intervals are its record)
    statistics_stop: bool = False
    statistics_batch: float = 20.0
    statistics_transient: float = 20.0
    statistics_min_batches: int = 10
    statistics_fraction_tolerance: float = 0.05
    statistics_relative_tolerance: float = 0.10
    statistics_event_threshold: float = 0.0
    # steps of dt that one step spans where the motion is smooth (numerics/kernel.py): in
    # contact, neither stuck nor at rest, clear of every switch; 1: every step is dt.
    # Fewer at a point whose delay t_n0 they would resolve by less than
    # min_steps_per_delay (coarse_at)
    coarse_steps: int = 1
    # the method of those steps: the integrator's own (linear_acceleration, second order)
    # or rk4, fourth order, which also takes the improved law's steps where each of its
    # rows acts by its mean force (numerics/rk4.py)
    coarse_method: str = "linear_acceleration"
    # rk4 only: coarse steps after the run's first contact event (stick, rest, loss of
    # contact, a reversal) too, between the events' images in the history (numerics/
    # breaks.py); false: only before it, the smooth start of a run and a decay to
    # stationary drilling (docs/model.md says why that is the default)
    coarse_after_events: bool = False
    min_steps_per_delay: float = 10.0  # dt must resolve t_n0 = 2π/(nΩ0) by this factor
    surface_nodes_per_step: float = 2.0  # surface nodes per angle turned in one step
    iteration_tolerance: float = 1e-9  # relative velocity tolerance of the implicit step
    max_iterations: int = 20

    def __post_init__(self) -> None:
        check_real("solver.dt", self.dt, lower=0.0, lower_open=True, unit="s")
        check_real("solver.duration", self.duration, lower=0.0, lower_open=True, unit="s")
        if self.dt > self.duration / 20:
            raise ParameterError(
                "solver.dt", self.dt, f"<= solver.duration / 20 = {self.duration / 20:g}", "s"
            )
        check_real(
            "solver.window", self.window, lower=0.0, upper=self.duration, lower_open=True, unit="s"
        )
        if self.window >= self.duration:
            raise ParameterError(
                "solver.window", self.window, f"less than solver.duration = {self.duration}", "s"
            )
        if self.window < 10 * self.dt:
            raise ParameterError("solver.window", self.window, "at least 10 steps", "s")
        check_choice("solver.integrator", self.integrator, INTEGRATORS)
        check_choice("solver.depth_of_cut", self.depth_of_cut, DEPTH_FORMULATIONS)
        check_choice("solver.rest_torque", self.rest_torque, tuple(REST_TORQUES))
        # Φ̇(0+) and U̇(0+) relative to Ω0 and V0 (a forced lift-off needs U̇ of -50 V0);
        # far beyond these, every run diverges
        check_real("solver.kick", self.kick, lower=0.0, upper=10.0)
        check_real("solver.axial_kick", self.axial_kick, lower=-100.0, upper=100.0)
        check_real(
            "solver.stationary_tolerance", self.stationary_tolerance, lower=0.0, lower_open=True
        )
        check_real("solver.bounce_tolerance", self.bounce_tolerance, lower=0.0)
        check_real("solver.decay_rate", self.decay_rate, lower=0.0, lower_open=True, unit="1/s")
        check_real("solver.decay_ceiling", self.decay_ceiling, lower=0.0, upper=1.0)
        check_real(
            "solver.early_stop_tolerance",
            self.early_stop_tolerance,
            lower=0.0,
            upper=0.1 * self.stationary_tolerance,
            lower_open=True,
        )
        check_real("solver.check_interval", self.check_interval, lower=self.dt, unit="s")
        check_real("solver.settle_tolerance", self.settle_tolerance, lower=0.0, upper=1.0)
        check_real(
            "solver.settle_fraction_tolerance", self.settle_fraction_tolerance, lower=0.0, upper=1.0
        )
        check_integer("solver.settle_checks", self.settle_checks, lower=1, upper=1000)
        check_real("solver.min_steps_per_delay", self.min_steps_per_delay, lower=2.0)
        check_integer("solver.coarse_steps", self.coarse_steps, lower=1, upper=64)
        if self.coarse_steps > 1 and self.integrator == "rk4":
            raise ParameterError(
                "solver.coarse_steps",
                self.coarse_steps,
                "1 with solver.integrator = rk4 (coarse steps are taken by the linear "
                "acceleration integrator; solver.coarse_method chooses their method)",
            )
        check_choice("solver.coarse_method", self.coarse_method, COARSE_METHODS)
        check_real("solver.surface_nodes_per_step", self.surface_nodes_per_step, lower=0.5)
        check_real(
            "solver.iteration_tolerance", self.iteration_tolerance, lower=0.0, lower_open=True
        )
        check_integer("solver.max_iterations", self.max_iterations, lower=1, upper=1000)
        check_real(
            "solver.statistics_batch", self.statistics_batch, lower=self.check_interval, unit="s"
        )
        check_real("solver.statistics_transient", self.statistics_transient, lower=0.0, unit="s")
        check_integer(
            "solver.statistics_min_batches",
            self.statistics_min_batches,
            lower=MIN_BATCHES,
            upper=100_000,
        )
        for name in ("statistics_fraction_tolerance", "statistics_relative_tolerance"):
            check_real(f"solver.{name}", getattr(self, name), lower=0.0, upper=1.0, lower_open=True)
        check_real(
            "solver.statistics_event_threshold",
            self.statistics_event_threshold,
            lower=0.0,
            upper=1.0,
        )
        if self.statistics_stop and not self.early_stop:
            raise ParameterError(
                "solver.statistics_stop", True, "false unless solver.early_stop is true"
            )
        for name in ("early_stop", "settle_stop", "coarse_after_events", "statistics_stop"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(f"solver.{name}", getattr(self, name), "true or false")
        if self.early_stop and self.settle_stop:
            # the settled-motion test reads every check interval of the last window at
            # every check, a cost that grows as 1 / check_interval²
            shortest = self.window / SETTLE_BLOCKS_PER_WINDOW
            if self.check_interval < shortest * (1.0 - 1e-12):
                raise ParameterError(
                    "solver.check_interval",
                    self.check_interval,
                    f">= solver.window / {SETTLE_BLOCKS_PER_WINDOW} = {shortest:g} while "
                    "solver.settle_stop is true (or set solver.settle_stop=false)",
                    "s",
                )
        self.check_memory(1)

    @property
    def bytes_per_step(self) -> float:
        """Buffer bytes per step: seven float64 histories, the flags, and the share of
        a check interval's statistics (the settled-motion stop's record)."""
        return 7 * 8 + 1 + 8 * layout.N_BLOCK * self.dt / self.check_interval

    @property
    def buffer_bytes(self) -> float:
        """Bytes of the buffers one run keeps (``bytes_per_step``).

        Computed in floating point, so that a step far too small for the duration is
        refused by ``check_memory`` rather than overflowing an integer.
        """
        return self.bytes_per_step * (self.duration / self.dt + 1.0)

    def check_memory(self, workers: int) -> None:
        """Raise unless ``workers`` runs' buffers fit in half of this machine's memory."""
        budget = 0.5 * _physical_memory() / workers
        if self.buffer_bytes > budget:
            longest = budget / self.bytes_per_step * self.dt
            raise ParameterError(
                "solver.duration",
                self.duration,
                f"<= {longest:.4g} s at dt = {self.dt:g} s with {workers} worker(s): a run keeps "
                f"{self.bytes_per_step:.0f} bytes per step, and the runs must fit in half of the "
                f"{_physical_memory() / 2**30:.0f} GiB of memory",
                "s",
            )

    @property
    def n_steps(self) -> int:
        return int(round(self.duration / self.dt))

    @property
    def check_steps(self) -> int:
        """Steps per check interval."""
        return max(1, int(round(self.check_interval / self.dt)))

    def coarse_at(self, rotation_speed: float, drillstring: DrillString) -> int:
        """Stored steps per coarse step at a point: at most ``coarse_steps``, resolving the
        stationary delay t_n0 by ``min_steps_per_delay`` as dt does, and, where the early
        stops are on, dividing the check interval (a coarse step never crosses its end)."""
        delay = drillstring.stationary_delay(rotation_speed)
        coarse = max(1, min(self.coarse_steps, int(delay / (self.min_steps_per_delay * self.dt))))
        if self.early_stop:
            while self.check_steps % coarse:
                coarse -= 1
        return coarse

    def check_point(self, omega0, nu, drillstring: DrillString) -> None:
        """Raise before any work if (ω0, ν) cannot be simulated with these options.

        ``omega0`` and ``nu`` are numbers or arrays of points; an array is checked in
        turn for the plane's range, ν > 0, then dt against the stationary delay at its
        fastest rotation (the shortest delay), so that the error names the first check
        that fails.
        """
        omega0, nu = check_plane_point(omega0, nu)
        if np.any(nu <= 0.0):
            first = float(np.atleast_1d(nu)[np.atleast_1d(nu) <= 0.0][0])
            raise ParameterError("nu", first, "> 0 for a simulation (ν = 0 does not drill)")
        rotation_speed, _ = to_dimensional(float(np.max(omega0)), 1.0, drillstring)
        self.check_resolves_delay(rotation_speed, drillstring)

    def check_resolves_delay(self, rotation_speed: float, drillstring: DrillString) -> None:
        """Raise unless dt resolves the stationary delay t_n0 = 2π/(nΩ0) by the margin."""
        delay = drillstring.stationary_delay(rotation_speed)
        limit = delay / self.min_steps_per_delay
        if self.dt > limit:
            raise ParameterError(
                "solver.dt",
                self.dt,
                f"<= t_n0 / min_steps_per_delay = {limit:.4g} s at Ω0 = {rotation_speed:.4g} rad/s",
                "s",
            )


def _physical_memory() -> float:
    """Bytes of memory of this machine (16 GiB where the system does not say)."""
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 16.0 * 2**30


def split_options(model, options: dict) -> tuple[BitRockLaw, SolverOptions]:
    """Route keyword options to the bit-rock law or the solver; unknown names are errors.

    ``model`` is a law's name (its options come from ``options``) or a law object.
    """
    if isinstance(model, BitRockLaw):
        law_keys: set[str] = set()
    else:
        check_choice("model", model, tuple(LAWS))
        law_keys = law_option_names(model)
    solver_keys = {f.name for f in fields(SolverOptions)}
    for key in options:
        if key not in law_keys | solver_keys:
            known = ", ".join(sorted(law_keys | solver_keys))
            raise ParameterError(key, options[key], f"a known option: {known}")
    if not isinstance(model, BitRockLaw):
        model = make_law(model, **{k: v for k, v in options.items() if k in law_keys})
    solver = SolverOptions(**{k: v for k, v in options.items() if k in solver_keys})
    return model, solver


@dataclass(frozen=True)
class PointResult:
    """Label and window metrics of one run."""

    label: int
    status: int
    metrics: np.ndarray  # (outputs.N_METRICS,) float64

    @property
    def label_name(self) -> str:
        return LABEL_NAMES[self.label]

    def as_dict(self) -> dict:
        return metrics_dict(self.metrics)


def metrics_dict(metrics: np.ndarray) -> dict:
    return {name: float(metrics[k]) for k, name in enumerate(METRIC_NAMES)}


class Simulator:
    """Runs points of the plane for one drill string, bit-rock law and solver setting."""

    def __init__(
        self,
        drillstring: DrillString | None = None,
        law: BitRockLaw | None = None,
        options: SolverOptions | None = None,
    ):
        for name, value, kind in (
            ("drillstring", drillstring, DrillString),
            ("model", law, BitRockLaw),
            ("options", options, SolverOptions),
        ):
            if value is not None and not isinstance(value, kind):
                raise ParameterError(name, value, f"a {kind.__name__} (or None for the default)")
        self.drillstring = drillstring or DrillString()
        self.law = law or OriginalLaw()
        self.options = options or SolverOptions()
        n = self.options.n_steps + 1
        self._law_par, self._rows = self.law.kernel_parameters(self.drillstring, self.options.dt)
        self._phases = np.zeros((3, self._rows.shape[1]))  # phases, scratch, pending advance
        self._pos, self._vel, self._ang, self._spd, self._dep, self._wob, self._tob = (
            np.empty(n) for _ in range(7)
        )
        self._flags = np.zeros(n, dtype=np.int8)
        self._surface = np.empty(1)
        blocks = self.options.n_steps // self.options.check_steps + 1
        self._blocks = np.empty((blocks, layout.N_BLOCK))  # the settled-motion stop's record
        self._events = np.empty(breaks.EVENT_FIELDS * breaks.EVENT_SLOTS)  # coarse steps' record
        # the window's states, reordered for its percentiles (the window of an early stop
        # included)
        window = int(round(self.options.window / self.options.dt))
        longest = max(window, EARLY_STOP_BLOCKS * self.options.check_steps)
        self._scratch = np.empty(min(longest, self.options.n_steps) + 1)
        self._last = None
        self._kernel = kernel_for(
            self.law.parts,
            self.options.integrator,
            self.options.depth_of_cut,
            self.law.kernel_key(),
            self.options.coarse_steps > 1,
            self.options.coarse_method,
        )
        self._par_template, self._opt_template = self._templates()
        self.kernel_seconds = 0.0  # time spent inside the compiled kernel
        self.compile_seconds = 0.0  # time spent compiling or loading it

    def check_point(self, omega0, nu) -> None:
        """Raise before any work if (ω0, ν), numbers or arrays of points, cannot be
        simulated with these options (``SolverOptions.check_point``)."""
        self.options.check_point(omega0, nu, self.drillstring)

    def stationary(self, omega0: float, nu: float) -> StationaryDrilling:
        """The law's stationary state at (ω0, ν)."""
        rotation_speed, feed_velocity = to_dimensional(omega0, nu, self.drillstring)
        return self.law.stationary(self.drillstring, rotation_speed, feed_velocity)

    def _templates(self):
        """The kernel's parameters that do not depend on the point (``_pack``), built once."""
        ds, opts = self.drillstring, self.options
        par = np.zeros(layout.N_PAR)
        par[layout.P_MASS], par[layout.P_INERTIA] = ds.mass, ds.inertia
        par[layout.P_INV_MASS], par[layout.P_INV_INERTIA] = 1.0 / ds.mass, 1.0 / ds.inertia
        par[layout.P_CA], par[layout.P_CT] = ds.axial_damping, ds.torsional_damping
        par[layout.P_KA], par[layout.P_KT] = ds.axial_stiffness, ds.torsional_stiffness
        par[layout.P_BLADES] = ds.n_blades
        par[layout.P_DT] = opts.dt
        par[layout.P_KICK] = opts.kick
        par[layout.P_AXIAL_KICK] = opts.axial_kick
        par[layout.P_REST_PROPORTIONAL] = REST_TORQUES[opts.rest_torque]
        par[layout.P_EARLY_TOL] = opts.early_stop_tolerance
        par[layout.P_ITER_TOL] = opts.iteration_tolerance
        par[layout.P_SETTLE_TOL] = opts.settle_tolerance
        par[layout.P_SETTLE_FRACTION_TOL] = opts.settle_fraction_tolerance
        opt = np.zeros(layout.N_OPT, dtype=np.int64)
        opt[layout.O_STEPS] = opts.n_steps
        opt[layout.O_WINDOW] = int(round(opts.window / opts.dt))
        opt[layout.O_EARLY] = int(opts.early_stop)
        opt[layout.O_MAX_ITER] = opts.max_iterations
        opt[layout.O_CHECK] = opts.check_steps
        opt[layout.O_SETTLE] = int(opts.settle_stop)
        # check intervals per half-window, rounded up: the two halves the settled-motion
        # stop compares cover at least the window its statistics then report
        opt[layout.O_SETTLE_HALF] = max(1, -(-int(opt[layout.O_WINDOW]) // (2 * opts.check_steps)))
        opt[layout.O_SETTLE_CHECKS] = opts.settle_checks
        opt[layout.O_COARSE_AFTER_EVENTS] = int(opts.coarse_after_events)
        opt[layout.O_STATS] = int(opts.statistics_stop)
        opt[layout.O_STATS_BATCH] = self.batch_blocks
        opt[layout.O_STATS_SKIP] = int(round(opts.statistics_transient / opts.check_interval))
        opt[layout.O_STATS_MIN] = opts.statistics_min_batches
        par[layout.P_STATS_FRACTION_TOL] = opts.statistics_fraction_tolerance
        par[layout.P_STATS_RELATIVE_TOL] = opts.statistics_relative_tolerance
        par[layout.P_STATS_THRESHOLD] = opts.statistics_event_threshold
        return par, opt

    @property
    def batch_blocks(self) -> int:
        """Check intervals per batch of the statistics (at least one)."""
        return max(1, int(round(self.options.statistics_batch / self.options.check_interval)))

    def _pack(self, omega0: float, nu: float):
        """The kernel's parameters at (ω0, ν): the templates with the point's stationary
        state, surface nodes and coarse step; (par, opt, surface nodes, stationary state)."""
        ds, opts = self.drillstring, self.options
        steady = self.stationary(omega0, nu)
        par, opt = self._par_template.copy(), self._opt_template.copy()
        par[layout.P_W0] = steady.weight_on_bit
        par[layout.P_V0], par[layout.P_OMEGA0] = steady.feed_velocity, steady.rotation_speed
        par[layout.P_PHI0] = steady.twist_offset
        sector = 2.0 * math.pi / ds.n_blades
        nodes = max(
            8, math.ceil(sector / (steady.rotation_speed * opts.dt) * opts.surface_nodes_per_step)
        )
        par[layout.P_NODE_SPACING] = sector / nodes
        par[layout.P_NODES_PER_RAD] = nodes / sector
        opt[layout.O_COARSE] = opts.coarse_at(steady.rotation_speed, ds)
        return par, opt, nodes, steady

    def _arguments(self, par, opt, metrics):
        return (
            par,
            opt,
            self._law_par,
            self._rows,
            self._phases,
            self._pos,
            self._vel,
            self._ang,
            self._spd,
            self._dep,
            self._wob,
            self._tob,
            self._flags,
            self._surface,
            self._blocks,
            self._events,
            self._scratch,
            metrics,
        )

    def compile(self, announce=None) -> bool:
        """Load the kernel from numba's cache or compile it; True if it was compiled.

        ``announce(message)`` is called before a compilation (the first run of a
        configuration on a machine), so that a user knows what the wait is.
        """
        par, opt, _, _ = self._pack(1.0, 1.0)
        metrics = np.zeros(N_METRICS)
        seconds, compiled = compile_kernel(
            self._kernel, self._arguments(par, opt, metrics), announce
        )
        self.compile_seconds += seconds
        return compiled

    def run(self, omega0: float, nu: float) -> PointResult:
        """Simulate one point; a numerical failure is returned as a status, never raised."""
        self.check_point(omega0, nu)
        status, metrics = self._simulate(float(omega0), float(nu))
        label = classify(
            status,
            metrics,
            self.options.stationary_tolerance,
            self.options.bounce_tolerance,
            self.options.decay_rate,
            self.options.decay_ceiling,
        )
        return PointResult(label=label, status=status, metrics=metrics)

    def run_many(self, omega0: np.ndarray, nu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Simulate points (ω0, ν) in turn: (statuses int8 (P,), metrics (P, N_METRICS)).

        A sweep's path: every point is checked before the first run (``check_point``
        over the array: where several points are invalid, the error names the first
        check that fails, not the first point), and no label is decided, the map
        deciding them from the metrics. Each point's metrics are those ``run`` gives it,
        to the last bit.
        """
        omega0, nu = np.atleast_1d(omega0), np.atleast_1d(nu)
        if omega0.ndim != 1:
            raise ParameterError("omega0", omega0.shape, "a flat array of points (one axis)")
        if omega0.shape != nu.shape:
            raise ParameterError("nu", nu.shape, f"one value per omega0 value {omega0.shape}")
        if omega0.size:
            self.check_point(omega0, nu)
        statuses = np.empty(omega0.size, dtype=np.int8)
        metrics = np.empty((omega0.size, N_METRICS))
        for k in range(omega0.size):
            statuses[k], metrics[k] = self._simulate(float(omega0[k]), float(nu[k]))
        return statuses, metrics

    def _simulate(self, omega0: float, nu: float) -> tuple[int, np.ndarray]:
        """(status, metrics) of one run at a point already checked."""
        par, opt, nodes, steady = self._pack(omega0, nu)
        if self._surface.shape[0] != nodes:
            self._surface = np.empty(nodes)
        metrics = np.zeros(N_METRICS)
        arguments = self._arguments(par, opt, metrics)
        if not self._kernel.overloads:
            self.compile()
        start = time.perf_counter()
        with np.errstate(all="ignore"):
            status = self._kernel(*arguments)
        self.kernel_seconds += time.perf_counter() - start
        if status != layout.OK:  # the window statistics of a failed run are not numbers
            kept = metrics[[layout.M_STEPS, layout.M_TIME, layout.M_D0]]
            metrics[:] = np.nan
            metrics[[layout.M_STEPS, layout.M_TIME, layout.M_D0]] = kept
        self._last = (omega0, nu, steady, int(metrics[layout.M_STEPS]))
        return int(status), metrics

    def histories(self) -> dict:
        """Views of the last run's stored histories up to its end (rotation_speed [rad/s],
        axial_velocity [m/s], depth_of_cut [m], bit_position [m], flags int8, layout.F_*),
        valid until the next run: for statistics taken in place (``irregular.py``)."""
        if self._last is None:
            raise RuntimeError("no run yet: call run() first")
        n = self._last[3] + 1
        return {
            "rotation_speed": self._spd[:n],
            "axial_velocity": self._vel[:n],
            "depth_of_cut": self._dep[:n],
            "bit_position": self._pos[:n],
            "flags": self._flags[:n],
        }

    def trajectory(self, every: int = 1) -> xr.Dataset:
        """Time series of the last run, every ``every``-th step, as a Dataset with units."""
        if self._last is None:
            raise RuntimeError("no run yet: call run() first")
        _, _, _, n_end = self._last
        dt = self.options.dt
        sl = slice(0, n_end + 1)
        t = np.arange(n_end + 1) * dt
        flags = self._flags[sl]
        variables = {
            "rotation_speed": (self._spd, "rad/s", "bit rotation speed Φ̇"),
            "axial_velocity": (self._vel, "m/s", "bit axial velocity U̇"),
            "depth_of_cut": (self._dep, "m", "depth of cut per revolution d"),
            "bit_angle": (self._ang, "rad", "bit angle Φ"),
            "bit_position": (self._pos, "m", "bit axial position U"),
            # the forces the kernel used, the set-valued reactions in stick and rest
            # included (from eqs. 7-8 at each step's end accelerations)
            "weight_on_bit": (self._wob, "N", "bit-rock axial force"),
            "torque_on_bit": (self._tob, "N m", "bit-rock torque"),
        }
        data = {
            name: ("time", values[sl][::every].copy(), {"units": unit, "long_name": long})
            for name, (values, unit, long) in variables.items()
        }
        for name, flag, long in (
            ("stuck", layout.F_STICK, "bit torsionally stuck"),
            ("resting", layout.F_REST, "bit axially at rest"),
            ("off_bottom", layout.F_LOOSE, f"bit {OUT_OF_CONTACT}"),
        ):
            data[name] = ("time", ((flags & flag) > 0)[::every], {"units": "1", "long_name": long})
        return xr.Dataset(
            data, coords={"time": ("time", t[::every], {"units": "s", "long_name": "time"})}
        )


def simulate_point(
    omega0: float, nu: float, model: str = "original", *, drillstring=None, **options
):
    """Fast path: label and window metrics of one run, as (label name, metrics dict)."""
    law, solver = split_options(model, options)
    result = Simulator(drillstring, law, solver).run(omega0, nu)
    return result.label_name, result.as_dict()


def simulate(
    omega0: float,
    nu: float,
    model: str = "original",
    *,
    drillstring: DrillString | None = None,
    every: int = 1,
    **options,
) -> xr.Dataset:
    """Simulate one point of the plane and return its time series.

    ``options`` are fields of ``SolverOptions`` (dt, duration, window, integrator,
    depth_of_cut, kick, ...) and of the law ``model`` (improved: n_rows, crushing_angle,
    sawtooth_peak, sawtooth); ``model`` is a law's name or a law object. The Dataset's
    attrs hold the label name and code, the kernel status and every window metric.
    """
    check_integer("every", every, lower=1)
    law, solver = split_options(model, options)
    sim = Simulator(drillstring, law, solver)
    result = sim.run(omega0, nu)
    out = sim.trajectory(every)
    rotation_speed, feed_velocity = to_dimensional(omega0, nu, sim.drillstring)
    out.attrs.update(
        {
            "label": result.label_name,
            "label_code": result.label,
            "status": STATUS_NAMES[result.status],
            "model": law.name,
            "omega0": float(omega0),
            "nu": float(nu),
            "rotation_speed_top": rotation_speed,
            "feed_velocity_top": feed_velocity,
            **{
                f"solver_{k}": (int(v) if isinstance(v, bool) else v)
                for k, v in asdict(solver).items()
            },
            **{f"model_{k}": v for k, v in law.options().items()},
            **result.as_dict(),
            "metric_units": "; ".join(f"{k} [{u}]" for k, u in METRIC_UNITS.items()),
        }
    )
    return out
