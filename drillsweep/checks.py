"""Which labels the numerics decide: the per-cell ``determined`` flag of a map.

A cell's label is **determined** when its motion comes out again with the step halved
and with the initial kick changed by a tiny relative amount (``check.kick_perturbation``,
1e-6 by default), both far below anything the model's inputs are known to: the same
label and, for a cell that does not settle, the same motion, its amplitudes (rotation
speed, depth of cut) within ``check.amplitude_tolerance`` relatively and its stick, rest
and bounce fractions within ``check.fraction_tolerance`` of the window (``same_motion``,
the rule ``drillsweep convergence`` compares steps by). Where it does not, the numerics
pick the motion, not the model: two motions compete for the cell, or the run wanders
(in the stick band the stick fraction of one cell came out 0.16 at 1 ms and 0.013 at
0.5 ms under the same label), and the map flags the cell instead of reporting its label
as a fact. A label check alone let such cells through: on a 60 × 60 map of the original
model, 4 % of the stick band's cells whose label it called determined changed their
label at a further halving of the step; of the 258 that the motion check calls
determined, one did, at one of three halvings (docs/reproduction.md).

The check costs up to two more runs per checked cell: the sweep (``sweep.check_labels``)
reruns at dt/2 only the cells the kicked rerun leaves determined. ``check.labels = all``
checks every cell (``make paper``); ``candidates`` (the default) checks only the cells
whose label could change, by a rule on the first run's own metrics (``candidates``):

* the label involves stick, bounce or a failure, or the cell lies in the stick band
  (ω0 < 2), where motions coexist, or within 10 % of its edge (ω0 < 2.2);
* a neighbour of the cell has another label (the boundaries);
* the second-half deviation lies within a factor of ten of a threshold the classifier
  compares it with: the stationary tolerance, or the ceiling below which a resolved
  decay counts as stationary (``solver.decay_ceiling``);
* the depth of cut came within 20 % of d0 of zero (contact nearly lost), or the
  rotation speed within 10 % of Ω0 of zero.

Every other cell is ``presumed`` determined: a smooth stationary or oscillating run far
from every threshold of the classifier, inside a region of its own label.
``tests/test_checks.py`` runs both ways on one grid and finds no presumed cell that the
full check calls undetermined; ``docs/reproduction.md`` gives the count on Fig. 5.
"""

import numpy as np

from .labels import (
    BIT_BOUNCE,
    DECAY_CEILING,
    FAILED,
    STATIONARY,
    STICK_SLIP,
    STICK_SLIP_AND_BIT_BOUNCE,
)
from .outputs import HALF_RANGES, METRIC_INDEX, RENAMED

CHECK_MODES = ("candidates", "all", "off")
CHECK_MODE = "candidates"  # the default of check.labels
KICK_PERTURBATION = 1e-6  # the kicked rerun's relative change of the kick (check.kick_perturbation)
# codes of the map's ``determined`` variable
UNDETERMINED, DETERMINED, PRESUMED, INFERRED = 0, 1, 2, 3
# INFERRED: a cell adaptive refinement labelled without a run (refine.py), never checked
DETERMINED_NAMES = ("undetermined", "determined", "presumed_determined", "inferred")

_DEVIATION = METRIC_INDEX["deviation_second_half"]
_DEPTH_MIN = METRIC_INDEX["depth_of_cut_min"]
_SPEED_MIN = METRIC_INDEX["rotation_speed_min"]
_D0 = METRIC_INDEX["stationary_depth_of_cut"]
_MOVING = (STICK_SLIP, BIT_BOUNCE, STICK_SLIP_AND_BIT_BOUNCE, FAILED)
MARGIN = 10.0  # how far from a threshold of the classifier a cell must lie to be skipped
# the depth of cut, relative to d0, below which contact counts as nearly lost. It lies
# below the oscillating cycles' own: on the Fig. 5 maps every oscillating cell beyond
# ω0 = 2 that nothing else flags comes to rest axially on the wear flats, which bound its
# cycle at a depth of cut of 0.25-0.37 d0 (original) and 0.28-0.37 d0 (improved). A
# margin of 0.3 (with the checked band's edge at 2.0) cut through that population: it
# checked 6 021 and 1 393 such cells, of which 4, all at ω0 = 2.00-2.18 beside the band,
# were undetermined in the full check (the band's margin below takes them now). On the
# maps tried, any margin up to 0.25 picks the same cells (none reaches below 0.25 d0
# without another criterion): 0.2 keeps a clearance below the rest-bounded cycles
CONTACT_MARGIN = 0.2
# ω0 below which stick-slip and coexisting motions compete (the stick band, in which
# docs/reproduction.md and ``convergence.bands`` count cells) ...
STICK_BAND = 2.0
# ... and below which every cell is checked: the band with 10 % at its edge. On the
# Fig. 5 maps the cells that only the band brings to the check are 3 517 (original) and
# 5 059 (improved) oscillating cells, of which 11 and 177 (146 of them at ω0 < 1) are
# undetermined in the full check
CHECKED_BAND = 1.1 * STICK_BAND  # 2.2


def has_other_neighbour(labels: np.ndarray) -> np.ndarray:
    """Cells of a 2-D label array with a 4-neighbour of another label."""
    other = np.zeros(labels.shape, bool)
    other[1:] |= labels[1:] != labels[:-1]
    other[:-1] |= labels[:-1] != labels[1:]
    other[:, 1:] |= labels[:, 1:] != labels[:, :-1]
    other[:, :-1] |= labels[:, :-1] != labels[:, 1:]
    return other


def candidates(
    labels: np.ndarray,
    metrics: np.ndarray,
    shape: tuple[int, int],
    rotation_speed: np.ndarray,
    stationary_tolerance: float,
    decay_ceiling: float = DECAY_CEILING,
    omega0: np.ndarray | None = None,
) -> np.ndarray:
    """Flat indices of the cells whose label could change (module docstring).

    ``labels`` (P,) and ``metrics`` (P, N_METRICS) of the first runs over the grid of
    ``shape`` (C order); ``rotation_speed`` (P,) is each cell's Ω0 [rad/s], ``omega0``
    (P,) its dimensionless ω0 (None: no cell is taken for lying in the stick band).
    """
    labels = np.asarray(labels)
    with np.errstate(invalid="ignore"):
        deviation = metrics[:, _DEVIATION]
        near_tolerance = np.zeros(deviation.shape, bool)
        for threshold in (stationary_tolerance, decay_ceiling):
            near_tolerance |= (deviation >= threshold / MARGIN) & (deviation <= threshold * MARGIN)
        grazing = metrics[:, _DEPTH_MIN] < CONTACT_MARGIN * metrics[:, _D0]
        stopping = metrics[:, _SPEED_MIN] < rotation_speed / MARGIN
    in_stick_band = np.zeros(labels.shape, bool) if omega0 is None else omega0 < CHECKED_BAND
    could_change = (
        np.isin(labels, _MOVING)
        | in_stick_band
        | has_other_neighbour(labels.reshape(shape)).ravel()
        | near_tolerance
        | grazing
        | stopping
        | ~np.isfinite(deviation)
    )
    return np.flatnonzero(could_change)


AMPLITUDES = ("rotation_speed_amplitude", "depth_of_cut_amplitude")
FRACTIONS = ("stick_fraction", "rest_fraction", "bounce_fraction")
# how far a rerun's motion may move and still be the same (``same_motion``): the default
# of check.amplitude_tolerance and check.fraction_tolerance, and of the convergence report
AMPLITUDE_TOLERANCE = 0.03  # relative
FRACTION_TOLERANCE = 0.03  # of the window


def same_motion(a, b, rel: float = AMPLITUDE_TOLERANCE, fraction_tol: float = FRACTION_TOLERANCE):
    """Per cell: whether two runs' amplitudes agree within ``rel`` of ``b``'s and their
    stick, rest and bounce fractions within ``fraction_tol``.

    ``a`` and ``b`` map the names of ``AMPLITUDES`` and ``FRACTIONS`` (the map's
    variables) to arrays of one shape; ``motion_variables`` makes them of metrics.
    """
    ok = np.ones(np.shape(a[AMPLITUDES[0]]), bool)
    with np.errstate(invalid="ignore"):
        for name in AMPLITUDES:
            ok &= np.abs(a[name] - b[name]) <= rel * np.abs(b[name])
        for name in FRACTIONS:
            ok &= np.abs(a[name] - b[name]) <= fraction_tol
    return ok


def motion_variables(metrics: np.ndarray) -> dict:
    """The variables ``same_motion`` compares, from metrics (P, N_METRICS)."""
    metrics = np.asarray(metrics)
    out = {}
    for name, high, low, *_ in HALF_RANGES:
        out[name] = 0.5 * (metrics[:, METRIC_INDEX[high]] - metrics[:, METRIC_INDEX[low]])
    for name in FRACTIONS:
        out[name] = metrics[:, METRIC_INDEX[RENAMED[name][0] if name in RENAMED else name]]
    return out


def determination(
    labels: np.ndarray,
    rechecks: list[np.ndarray],
    checked: np.ndarray,
    metrics: np.ndarray | None = None,
    recheck_metrics: list[np.ndarray] | None = None,
    rel: float = AMPLITUDE_TOLERANCE,
    fraction_tol: float = FRACTION_TOLERANCE,
):
    """The ``determined`` codes (P,) int8: checked cells whose motion every recheck gives
    again are DETERMINED, the other checked ones UNDETERMINED, unchecked ones PRESUMED.

    ``rechecks`` are the reruns' labels (P,); with ``metrics`` (P, N_METRICS) of the first
    runs and ``recheck_metrics`` of the reruns, a cell that is neither stationary nor
    failed must also keep its motion (``same_motion``), else its label alone.
    """
    labels = np.asarray(labels)
    codes = np.full(labels.size, PRESUMED, dtype=np.int8)
    same = np.ones(checked.size, bool)
    for again in rechecks:
        same &= np.asarray(again)[checked] == labels[checked]
    if metrics is not None:
        first = motion_variables(np.asarray(metrics)[checked])
        # a stationary run has no motion to keep, and a failed one no metrics (NaN): their
        # labels alone are compared
        settled = np.isin(labels[checked], (STATIONARY, FAILED))
        for again in recheck_metrics:
            rerun = motion_variables(np.asarray(again)[checked])
            same &= settled | same_motion(first, rerun, rel, fraction_tol)
    codes[checked] = np.where(same, DETERMINED, UNDETERMINED)
    return codes


def flag_attributes(
    mode: str,
    perturbation: float,
    rel: float = AMPLITUDE_TOLERANCE,
    fraction_tol: float = FRACTION_TOLERANCE,
) -> dict:
    """CF flag attributes of the map's ``determined`` variable."""
    return {
        "long_name": "whether the numerics decide the cell's label",
        "flag_values": np.arange(len(DETERMINED_NAMES), dtype=np.int8),
        "flag_meanings": " ".join(DETERMINED_NAMES),
        "comment": (
            "determined: the same label at dt/2 and with the kick changed by a relative "
            f"{perturbation:g}, and where the cell does not settle the same amplitudes "
            f"(within {rel:g} relatively) and stick, rest and bounce fractions (within "
            f"{fraction_tol:g} of the window); undetermined: not; presumed_determined: not "
            "checked, far from every threshold of the classifier; inferred: not simulated, "
            f"labelled by adaptive refinement (check.labels = {mode}; drillsweep/checks.py)"
        ),
    }


# why an irregular cell is undetermined (the map's ``undetermined_reason``)
REASONS = (
    "none",
    "window_rule",  # not irregular: the window check above decides the cell
    "label_undecided",  # an interval at dt holds the event threshold
    "label_changes_at_half_step",
    "statistics_move_at_half_step",  # a fraction's intervals at dt and dt/2 do not overlap
    "not_converged_at_cap",
    "long_run_failed",
    "label_undecided_at_half_step",  # decided at dt (the map's label), not at dt/2
)
REASON_CODES = {name: k for k, name in enumerate(REASONS)}
COMPARED = ("stick_fraction", "rest_fraction", "off_bottom_fraction", "rotation_speed_mean")


def statistical_determination(values: dict, threshold: float, require_convergence: bool = True):
    """(determined codes, reason codes) (P,) int8 of irregular cells from their long runs.

    ``values`` maps the stage's field names (``irregular.STAGE_FIELDS``) to arrays (P,).
    An irregular cell is DETERMINED where its label from the intervals is decided at dt
    and at dt/2, the same at both, the intervals of its stick, rest and off-bottom
    fractions and mean rotation speed at dt and dt/2 overlap (|m − m'| <= h + h'), and
    both long runs converged (with ``require_convergence``); else UNDETERMINED, with its
    reason: where several apply, the first of long_run_failed, label_undecided (at dt),
    label_undecided_at_half_step, label_changes_at_half_step,
    statistics_move_at_half_step, not_converged_at_cap.
    """

    def pair(name, suffix=""):
        return values[f"{name}{suffix}"], values[f"{name}_interval{suffix}"]

    from .labels import statistical_labels

    shape = np.shape(values["motion"])
    labels, decided = statistical_labels(
        pair("stick_fraction"), pair("off_bottom_fraction"), threshold
    )
    labels_half, decided_half = statistical_labels(
        pair("stick_fraction", "_half_step"), pair("off_bottom_fraction", "_half_step"), threshold
    )
    overlap = np.ones(shape, bool)
    with np.errstate(invalid="ignore"):
        for name in COMPARED:
            (m, h), (m2, h2) = pair(name), pair(name, "_half_step")
            overlap &= np.abs(m - m2) <= h + h2
        converged = (values["converged"] == 1.0) & (values["converged_half_step"] == 1.0)
    failed = (np.nan_to_num(values["status"]) != 0) | (
        np.nan_to_num(values["status_half_step"]) != 0
    )
    reasons = np.full(shape, REASON_CODES["none"], np.int8)
    checks = (
        ("not_converged_at_cap", ~converged if require_convergence else np.zeros(shape, bool)),
        ("statistics_move_at_half_step", ~overlap),
        ("label_changes_at_half_step", labels != labels_half),
        ("label_undecided_at_half_step", ~decided_half),
        ("label_undecided", ~decided),
        ("long_run_failed", failed),
    )
    for name, where in checks:  # a later entry overrides an earlier one
        reasons[where] = REASON_CODES[name]
    codes = np.where(reasons == REASON_CODES["none"], DETERMINED, UNDETERMINED).astype(np.int8)
    return codes, reasons, labels
