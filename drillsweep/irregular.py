"""The stick band answered: each cell's motion, its long-run statistics and its states.

Where the first run of a cell (``solver.duration``, the window labels of ``labels.py``)
neither dies out nor settles, the label check runs this stage on it, in a worker, one
tile of cells at a time (``run_tile``):

1. **the twin** (``lyapunov.py``): a run of ``horizon`` seconds with the kick changed by
   ``twin_perturbation`` relatively, against the first ``horizon`` seconds of the long
   run; its finite-time exponent λ calls the motion ``irregular`` above
   ``irregular_exponent``, else ``periodic`` (a limit cycle, periodic stick-slip, or a
   slow approach to one: the window check decides those cells as before);
2. **the long runs** of an irregular cell, at dt and at dt/2: each until its batch-means
   intervals are within the solver's tolerances (``solver.statistics_*``, the kernel's
   statistics stop), at most ``cap`` seconds; their statistics (``batch_means.py``)
   decide the cell's label and whether it is determined (``labels.statistical_labels``,
   ``checks.statistical_determination``).

Every cell of the stick band (ω0 below ``checks.CHECKED_BAND``) also runs ``replicas``
replicas of its first run with the kick spread evenly over ±``replica_spread``
relatively; with the first run they are a family of small disturbances, and the share of
them that end in stationary drilling, with its standard error, is the cell's basin
stability of stationary drilling against that family (Menck et al., Nat. Phys. 9,
2013). Replicas that end in more than one state are a coexistence.
"""

import dataclasses
from dataclasses import dataclass

import numpy as np

from . import batch_means, lyapunov
from .labels import STATIONARY, classify
from .outputs import METRIC_INDEX
from .solver import Simulator
from .validation import ParameterError, check_integer, check_real

# the map's ``motion`` codes
NOT_EXAMINED, SETTLED, PERIODIC, IRREGULAR = 0, 1, 2, 3
MOTION_NAMES = ("not_examined", "settled", "periodic", "irregular")


@dataclass(frozen=True)
class StatisticsOptions:
    """The stage's settings (config section ``statistics``)."""

    # run the stage with the label check (check.labels candidates or all); off by default:
    # it costs some 0.3 s of a core per irregular cell (docs/reproduction.md)
    enabled: bool = False
    cap: float = 2000.0  # longest long run [s] (simulated time)
    # an irregular cell whose long runs stop at the cap, their intervals still wider than
    # the solver's tolerances, is undetermined (false: its label may still be determined)
    require_convergence: bool = True
    horizon: float = 40.0  # the twin's run [s]
    twin_perturbation: float = 1e-10  # the twin's relative change of the kick
    irregular_exponent: float = 0.1  # λ above which a motion is irregular [1/s]
    event_threshold: float = (
        0.01  # a stick (off-bottom) fraction above which a cell sticks (bounces)
    )
    # a long run goes on, up to the cap, until the stick and off-bottom fractions'
    # intervals lie wholly above or below event_threshold, so that its label is decided
    # (false: it stops once the intervals are within the tolerances alone)
    decide_labels: bool = True
    replicas: int = 4  # replicas of the first run per stick-band cell (0: none)
    replica_spread: float = 0.05  # their kicks' relative spread about the kick

    def __post_init__(self) -> None:
        for name in ("enabled", "require_convergence", "decide_labels"):
            if not isinstance(getattr(self, name), bool):
                raise ParameterError(f"statistics.{name}", getattr(self, name), "true or false")
        check_real("statistics.cap", self.cap, lower=0.0, lower_open=True, upper=1e5, unit="s")
        check_real("statistics.horizon", self.horizon, lower=0.0, lower_open=True, unit="s")
        check_real("statistics.twin_perturbation", self.twin_perturbation, lower=1e-14, upper=1e-3)
        check_real("statistics.irregular_exponent", self.irregular_exponent, lower=0.0, unit="1/s")
        check_real("statistics.event_threshold", self.event_threshold, lower=0.0, upper=1.0)
        check_integer("statistics.replicas", self.replicas, lower=0, upper=64)
        check_real("statistics.replica_spread", self.replica_spread, lower=0.0, upper=0.5)


# what a cell's stage returns, in this order (STAGE_INDEX): the motion, the twins'
# exponent, then the long runs' statistics at dt and at dt/2 (mean and half-width of
# each quantity, the shares of batches with each event, the time, the stop), then the
# replicas' states
_RUN_FIELDS = (
    *(f"{name}{part}" for name in batch_means.QUANTITY_NAMES for part in ("", "_interval")),
    *batch_means.SHARES,
    "time",
    "converged",
    "status",
)
STAGE_FIELDS = (
    "motion",
    "lyapunov_exponent",
    "lyapunov_span",
    *_RUN_FIELDS,
    *(f"{name}_half_step" for name in _RUN_FIELDS),
    "replicas",
    "stationary_share",
    "stationary_share_error",
)
STAGE_INDEX = {name: k for k, name in enumerate(STAGE_FIELDS)}
N_STAGE = len(STAGE_FIELDS)

_EARLY_STOP = METRIC_INDEX["early_stop"]


def long_run_options(solver, options: StatisticsOptions):
    """The solver of a long run: ``cap`` seconds, the statistics stop on (waiting for the
    events' labels with ``decide_labels``), no settled stop."""
    return dataclasses.replace(
        solver,
        duration=options.cap,
        window=min(solver.window, 0.5 * options.cap),
        early_stop=True,
        settle_stop=False,
        statistics_stop=True,
        statistics_event_threshold=options.event_threshold if options.decide_labels else 0.0,
    )


def long_run(simulator: Simulator, omega0: float, nu: float) -> dict:
    """The statistics of one long run: {field of _RUN_FIELDS: value}."""
    result = simulator.run(omega0, nu)
    opts = simulator.options
    steady = simulator.stationary(omega0, nu)
    d0 = 2.0 * np.pi * steady.feed_velocity / steady.rotation_speed
    if result.status != 0:
        return {"status": float(result.status), "converged": 0.0, "time": np.nan}
    per_batch = batch_means.batches(
        simulator.histories(),
        opts.dt,
        simulator.batch_blocks * opts.check_steps,
        int(round(opts.statistics_transient / opts.check_interval)) * opts.check_steps,
        opts.bounce_tolerance * d0,
    )
    intervals = {name: batch_means.interval(per_batch[name]) for name in batch_means.QUANTITY_NAMES}
    out = {"status": 0.0, "time": float(result.metrics[METRIC_INDEX["time_end"]])}
    for name, (mean, half) in intervals.items():
        out[name], out[f"{name}_interval"] = mean, half
    for name in batch_means.SHARES:
        out[name] = float(np.mean(per_batch[name])) if per_batch[name].size else np.nan
    # by the stop's rule, which tests no fewer than statistics_min_batches batches
    enough = per_batch["stick_fraction"].size >= opts.statistics_min_batches
    out["converged"] = float(
        enough
        and batch_means.converged(
            intervals, opts.statistics_fraction_tolerance, opts.statistics_relative_tolerance
        )
    )
    return out


def replica_kicks(kick: float, replicas: int, spread: float) -> np.ndarray:
    """The replicas' kicks: ``replicas`` values spread evenly over kick (1 ± spread),
    the first run's kick itself left out (it is the family's first member)."""
    if replicas == 0:
        return np.empty(0)
    q = np.linspace(-1.0, 1.0, replicas + 1 if replicas % 2 == 0 else replicas + 2)
    q = q[q != 0.0][:replicas] if replicas % 2 == 0 else np.delete(q, q.size // 2)[:replicas]
    return kick * (1.0 + spread * q)


def stationary_share(stationary: np.ndarray) -> tuple[float, float]:
    """(share, standard error) of the members of a family that end stationary: the
    binomial estimate p and sqrt(p (1 − p) / n)."""
    stationary = np.asarray(stationary, bool)
    n = stationary.size
    p = float(stationary.mean())
    return p, float(np.sqrt(p * (1.0 - p) / n))


class CellStage:
    """The stage's simulators for one physics, allocated once per tile."""

    def __init__(self, physics, options: StatisticsOptions):
        ds, law, solver = physics.drillstring, physics.law, physics.solver
        self.options, self.solver = options, solver
        long = long_run_options(solver, options)
        self.long = Simulator(ds, law, long)
        self.half = Simulator(ds, law, dataclasses.replace(long, dt=0.5 * solver.dt))
        twin_duration = max(options.horizon, 20 * solver.dt)
        twin = dataclasses.replace(
            solver,
            duration=twin_duration,
            window=min(solver.window, 0.5 * twin_duration),
            early_stop=False,
            settle_stop=False,
            kick=solver.kick * (1.0 + options.twin_perturbation),
        )
        self.twin = Simulator(ds, law, twin)
        self.replicas = [
            Simulator(ds, law, dataclasses.replace(solver, kick=float(kick)))
            for kick in replica_kicks(solver.kick, options.replicas, options.replica_spread)
        ]

    def seconds(self) -> float:
        return sum(s.kernel_seconds for s in (self.long, self.half, self.twin, *self.replicas))

    def run(self, omega0: float, nu: float, first_label: int, examine: bool) -> np.ndarray:
        """The stage's fields (N_STAGE,) of one cell: the long-run part where ``examine``
        (its first run neither died out nor settled), the replicas where there are any."""
        values = np.full(N_STAGE, np.nan)
        values[STAGE_INDEX["motion"]] = NOT_EXAMINED
        if examine:
            self._examine(omega0, nu, values)
        if self.replicas:
            labels = [first_label] + [
                classify(*_status_metrics(s.run(omega0, nu)), *self._tolerances())
                for s in self.replicas
            ]
            share, error = stationary_share(np.asarray(labels) == STATIONARY)
            values[STAGE_INDEX["replicas"]] = len(labels)
            values[STAGE_INDEX["stationary_share"]] = share
            values[STAGE_INDEX["stationary_share_error"]] = error
        return values

    def _tolerances(self):
        s = self.solver
        return s.stationary_tolerance, s.bounce_tolerance, s.decay_rate, s.decay_ceiling

    def _examine(self, omega0, nu, values) -> None:
        steady = self.long.stationary(omega0, nu)
        d0 = 2.0 * np.pi * steady.feed_velocity / steady.rotation_speed
        at_dt = long_run(self.long, omega0, nu)
        twin = self.twin.run(omega0, nu)
        if twin.status != 0 or at_dt["status"] != 0:
            values[STAGE_INDEX["status"]] = at_dt["status"] or twin.status
            return
        distance = lyapunov.separation(
            self.long.histories(), self.twin.histories(), steady.rotation_speed, d0
        )
        rate, span = lyapunov.exponent(distance, self.solver.dt)
        values[STAGE_INDEX["lyapunov_exponent"]] = rate
        values[STAGE_INDEX["lyapunov_span"]] = span
        irregular = rate > self.options.irregular_exponent
        values[STAGE_INDEX["motion"]] = IRREGULAR if irregular else PERIODIC
        if not irregular:
            return
        for name, value in at_dt.items():
            values[STAGE_INDEX[name]] = value
        for name, value in long_run(self.half, omega0, nu).items():
            values[STAGE_INDEX[f"{name}_half_step"]] = value


def _status_metrics(result):
    return result.status, result.metrics


def run_cells(physics, options, omega0, nu, first_labels, examine):
    """The stage on cells (ω0, ν) (P,) with their first runs' labels and whether each is
    examined: (statuses int8 (P,), the stage's fields (P, N_STAGE), kernel seconds)."""
    stage = CellStage(physics, options)
    values = np.empty((len(omega0), N_STAGE))
    for k in range(len(omega0)):
        point = float(omega0[k]), float(nu[k])
        values[k] = stage.run(*point, int(first_labels[k]), bool(examine[k]))
    statuses = np.nan_to_num(values[:, STAGE_INDEX["status"]]).astype(np.int8)
    return statuses, values, stage.seconds()


def settled_by_first_run(metrics: np.ndarray) -> np.ndarray:
    """Which first runs (P, N_METRICS) stopped because their motion settled."""
    return metrics[:, _EARLY_STOP] == 2.0
