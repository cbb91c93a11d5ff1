"""The stick band's stage (``irregular.py``): the cells whose first run neither died out
nor settled are run on to converged statistics, and those statistics label and decide
the irregular ones (``checks.statistical_determination``); the stage's map variables."""

import dataclasses
import functools
import hashlib

import numpy as np

from ..batch_means import QUANTITIES, SHARES
from ..checks import CHECKED_BAND, REASON_CODES, REASONS, statistical_determination
from ..irregular import (
    IRREGULAR,
    MOTION_NAMES,
    N_STAGE,
    PERIODIC,
    SETTLED,
    STAGE_FIELDS,
    STAGE_INDEX,
    settled_by_first_run,
)
from ..labels import FAILED, STATIONARY
from ..outputs import LABEL_CODES, METRIC_INDEX
from ..storage import SweepResults
from .labelling import label_metrics
from .runner import execute
from .spec import SweepSpec
from .summary import SweepSummary
from .tasks import stage_tile


@dataclasses.dataclass
class StageResult:
    """The stick band's stage over the grid (irregular.py): its fields (P, N_STAGE), NaN
    where it did not run, the irregular cells, their labels from the statistics, their
    ``determined`` codes and reasons (``checks.statistical_determination``)."""

    values: np.ndarray
    irregular: np.ndarray
    labels: np.ndarray
    determined: np.ndarray
    reasons: np.ndarray
    summary: SweepSummary

    def relabel(self, labels: np.ndarray) -> np.ndarray:
        """The grid's labels with those of the irregular cells whose label the statistics
        decide (``labels.statistical_labels``)."""
        out = np.array(labels, copy=True)
        decided = self.irregular & (self.reasons != REASON_CODES["label_undecided"])
        decided &= self.reasons != REASON_CODES["long_run_failed"]
        out[decided] = self.labels[decided]
        return out


def stick_band_stage(spec: SweepSpec, merged: SweepResults, labels, simulated=None):
    """Run the stick band's stage (``irregular.py``) where ``statistics.enabled``: the
    cells whose first run neither died out nor settled are examined, and every cell of
    the checked band runs the replicas. Returns a ``StageResult``, or None."""
    options = spec.statistics
    if spec.check == "off" or not options.enabled:
        return None
    metrics = merged.metrics
    moving = ~np.isin(labels, (STATIONARY, FAILED)) & ~settled_by_first_run(metrics)
    wanted = moving.copy()
    if options.replicas > 0:  # every cell of the checked band
        wanted |= spec.points(np.arange(spec.n_points))[0] < CHECKED_BAND
    if simulated is not None:
        moving, wanted = moving & simulated, wanted & simulated
    digest = hashlib.sha256(np.packbits(moving).tobytes() + labels.tobytes()).hexdigest()
    stage_spec = dataclasses.replace(spec, run_root=spec.run_root / "stick-band", stage=digest)
    task = functools.partial(
        stage_tile, options=options, first_labels=np.asarray(labels), examine=moving
    )
    saved, summary = execute(stage_spec, only=np.flatnonzero(wanted), task=task, n_values=N_STAGE)
    values = np.where(saved.done[:, None], saved.metrics, np.nan)
    fields = {name: values[:, k] for k, name in enumerate(STAGE_FIELDS)}
    irregular = fields["motion"] == IRREGULAR
    determined, reasons, stat_labels = statistical_determination(
        fields, options.event_threshold, options.require_convergence
    )
    reasons = np.where(irregular, reasons, REASON_CODES["window_rule"]).astype(np.int8)
    return StageResult(values, irregular, stat_labels, determined, reasons, summary)


def stage_variables(spec: SweepSpec, stage: StageResult, metrics: np.ndarray) -> dict:
    """The stick band's variables: each cell's motion and finite-time Lyapunov exponent,
    the long-run statistics of its irregular cells with their 95 % intervals (at dt, and
    at dt/2 as ``*_half_step``), the shares of batches with each event, why a cell is
    undetermined, and its replicas' stationary share (``irregular.py``)."""
    shape, dims = spec.shape, spec.dims
    options = spec.statistics

    def field(name):
        return stage.values[:, STAGE_INDEX[name]].reshape(shape)

    motion = np.nan_to_num(stage.values[:, STAGE_INDEX["motion"]]).astype(np.int8)
    window_labels = label_metrics(spec, np.zeros(len(motion), np.int8), metrics)
    motion[(motion == 0) & (window_labels == LABEL_CODES["stationary"])] = SETTLED
    motion[(motion == 0) & (metrics[:, METRIC_INDEX["early_stop"]] == 2.0)] = PERIODIC
    data = {
        "motion": (
            dims,
            motion.reshape(shape),
            {
                "long_name": "kind of motion of the cell",
                "flag_values": np.arange(len(MOTION_NAMES), dtype=np.int8),
                "flag_meanings": " ".join(MOTION_NAMES),
                "comment": "settled: the first run died out; periodic: it settled into a "
                "motion, or its twin's finite-time Lyapunov exponent is at most "
                f"{options.irregular_exponent:g} 1/s; irregular: above (drillsweep/irregular.py)",
            },
        ),
        "lyapunov_exponent": (
            dims,
            field("lyapunov_exponent"),
            {
                "units": "1/s",
                "long_name": "largest finite-time Lyapunov exponent",
                "comment": f"twins {options.twin_perturbation:g} apart in the kick over "
                f"{options.horizon:g} s, or until 1e-3 apart (drillsweep/lyapunov.py)",
            },
        ),
        "undetermined_reason": (
            dims,
            stage.reasons.reshape(shape),
            {
                "long_name": "why an irregular cell's statistics leave it undetermined",
                "flag_values": np.arange(len(REASONS), dtype=np.int8),
                "flag_meanings": " ".join(REASONS),
            },
        ),
    }
    data.update(_long_run_variables(spec, field))
    return data


def _long_run_variables(spec: SweepSpec, field) -> dict:
    """The long runs' statistics and the replicas' shares (``stage_variables``);
    ``field(name)`` is a stage field over the grid."""
    dims, options = spec.dims, spec.statistics
    batch = spec.physics.solver.statistics_batch
    data = {}
    for suffix, words in (("", ""), ("_half_step", ", at dt/2")):
        for name, unit, long_name in QUANTITIES:
            data[f"long_run_{name}{suffix}"] = (
                dims,
                field(f"{name}{suffix}"),
                {"units": unit, "long_name": f"long-run {long_name}{words}"},
            )
            data[f"long_run_{name}_interval{suffix}"] = (
                dims,
                field(f"{name}_interval{suffix}"),
                {
                    "units": unit,
                    "long_name": f"half-width of the 95 % batch-means interval of the "
                    f"long-run {long_name}{words}",
                },
            )
        data[f"long_run_converged{suffix}"] = (
            dims,
            field(f"converged{suffix}"),
            {
                "units": "1",
                "long_name": f"1 where the long run's intervals{words} of the fractions and "
                "the mean bit speed are within the tolerances (solver.statistics_*), at its "
                "stop or at the cap, 0 where not",
            },
        )
        data[f"long_run_time{suffix}"] = (
            dims,
            field(f"time{suffix}"),
            {"units": "s", "long_name": f"simulated time of the long run{words}"},
        )
    for name, event in zip(SHARES, ("a stick", "a bounce"), strict=True):
        data[name] = (
            dims,
            field(name),
            {
                "units": "1",
                "long_name": f"share of {batch:g} s batches of the long run with {event}",
            },
        )
    data["stationary_share"] = (
        dims,
        field("stationary_share"),
        {
            "units": "1",
            "long_name": "share of the replicas that end in stationary drilling",
            "comment": f"the first run and {options.replicas} replicas with the kick "
            f"spread over +-{options.replica_spread:g} relatively (basin stability)",
        },
    )
    data["stationary_share_error"] = (
        dims,
        field("stationary_share_error"),
        {"units": "1", "long_name": "standard error of stationary_share"},
    )
    share = field("stationary_share")
    with np.errstate(invalid="ignore"):
        coexisting = (share > 0.0) & (share < 1.0)
    data["coexistence"] = (
        dims,
        coexisting.astype(np.int8),
        {
            "long_name": "whether replicas of the cell end in stationary drilling and in motion",
            "flag_values": np.array([0, 1], np.int8),
            "flag_meanings": "one_state coexisting_states",
        },
    )
    return data
