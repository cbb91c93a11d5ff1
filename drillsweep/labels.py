"""The label of a run, from its stored metrics: what motion the drill string settled into.

Labels are decided from the metrics a run reports (``outputs.METRICS``), not in the
kernel: a sweep stores metrics, and the map builder labels them, so that a change of a
rule here relabels saved tiles without simulating them again. The labels, their codes
and colours are declared in ``outputs.LABELS``.

Rules (over the evaluation window, the last ``window`` seconds of the run):

* ``stick_slip``: the bit was torsionally stuck (Φ̇ = 0 held by the rock) at some time;
* ``bit_bounce``: the bit lifted off the rock at some time, by a clearance (−d) of more
  than ``bounce_tolerance`` (default 1 %) of the stationary depth of cut d0; a grazing
  contact loss below that clearance lasts a few steps, comes and goes with the step
  size, and does not count;
* ``stick_slip_and_bit_bounce``: both;
* ``stationary``: neither, and the perturbation dies out in both motions: over the
  second half of the window max |Φ̇ − Ω0|/Ω0 and max |d − d0|/d0 both stay below
  ``stationary_tolerance`` (default 1e-3), or the run resolves their decay: the second
  half's maximum deviation is below ``decay_ceiling`` (default 5 %) and smaller than the
  first half's by a rate of at least ``decay_rate`` (default 0.025 1/s, a fall by 22 %
  over the 10 s between the halves of a 20 s window); both are solver options
  (``solver.decay_rate``, ``solver.decay_ceiling``) that only the labels read;
* ``oscillating``: neither, and a vibration of larger relative amplitude remains
  (a limit cycle, or a perturbation that decays too slowly to die out in the run);
* ``failed``: the kernel returned a non-zero status (``outputs.STATUSES``).
"""

import numpy as np

from .outputs import LABEL_CODES, LABEL_NAMES, METRIC_INDEX

STATIONARY = LABEL_CODES["stationary"]
OSCILLATING = LABEL_CODES["oscillating"]
STICK_SLIP = LABEL_CODES["stick_slip"]
BIT_BOUNCE = LABEL_CODES["bit_bounce"]
STICK_SLIP_AND_BIT_BOUNCE = LABEL_CODES["stick_slip_and_bit_bounce"]
FAILED = LABEL_CODES["failed"]

_STICK = METRIC_INDEX["stick_fraction"]
_DEPTH_MIN = METRIC_INDEX["depth_of_cut_min"]
_DEVIATION = METRIC_INDEX["deviation_second_half"]
_DEVIATION_FIRST = METRIC_INDEX["deviation_first_half"]
_WINDOW = METRIC_INDEX["window_length"]

# A perturbation near the stability boundary decays at a few hundredths per second and
# is still above the tolerance after 60 s; its decay between the two halves of the
# window is what decides it. The maxima of a settled limit cycle move by less than
# 0.01 1/s between the halves (99 % of the oscillating cells of both Fig. 5 maps), so a
# rate 2.5 times that is a resolved decay; the ceiling keeps large motions (limit cycles
# reach 0.6 and more) out of the rule. On the original Fig. 5 map the rule labels
# stationary exactly the 200 cells of the column just right of the linear boundary,
# whose measured rates (-0.063 to -0.033 1/s) are the linear theory's (-0.062 to -0.032).
DECAY_RATE = 0.025  # [1/s]
DECAY_CEILING = 0.05  # [1] relative deviation
_D0 = METRIC_INDEX["stationary_depth_of_cut"]


def classify_many(
    statuses,
    metrics,
    stationary_tolerance: float,
    bounce_tolerance: float,
    decay_rate: float = DECAY_RATE,
    decay_ceiling: float = DECAY_CEILING,
):
    """Label codes (int8) of runs from their statuses (P,) and metrics (P, N_METRICS)."""
    statuses = np.asarray(statuses)
    metrics = np.asarray(metrics, dtype=float).reshape(statuses.size, -1)
    with np.errstate(invalid="ignore", divide="ignore"):
        stuck = metrics[:, _STICK] > 0.0
        loose = metrics[:, _DEPTH_MIN] < -bounce_tolerance * metrics[:, _D0]
        deviation, first = metrics[:, _DEVIATION], metrics[:, _DEVIATION_FIRST]
        rate = np.log(deviation / first) / (0.5 * metrics[:, _WINDOW])
        decaying = (deviation < decay_ceiling) & (rate <= -decay_rate)
        settled = (deviation <= stationary_tolerance) | decaying
    labels = np.where(settled, STATIONARY, OSCILLATING)
    labels = np.where(loose, BIT_BOUNCE, labels)
    labels = np.where(stuck, STICK_SLIP, labels)
    labels = np.where(stuck & loose, STICK_SLIP_AND_BIT_BOUNCE, labels)
    labels = np.where(statuses.ravel() != 0, FAILED, labels)
    return labels.astype(np.int8)


def classify(
    status: int,
    metrics,
    stationary_tolerance: float,
    bounce_tolerance: float,
    decay_rate: float = DECAY_RATE,
    decay_ceiling: float = DECAY_CEILING,
):
    """Label code of one run from the kernel's status and window metrics.

    The tolerances are the solver's (``SolverOptions``, whose defaults they have there);
    ``decay_rate`` and ``decay_ceiling`` default to this module's constants, which are
    the solver's defaults too.
    """
    return int(
        classify_many(
            [status], metrics, stationary_tolerance, bounce_tolerance, decay_rate, decay_ceiling
        )[0]
    )


def cf_attributes() -> dict:
    """CF flag attributes for a label variable."""
    return {
        "flag_values": np.arange(len(LABEL_NAMES), dtype=np.int8),
        "flag_meanings": " ".join(LABEL_NAMES),
        "long_name": "motion state of the drill string",
        "comment": "integer codes, named by flag_meanings; ds.drill.plot() draws them as "
        "categories (after import drillsweep)",
    }


def statistical_labels(stick, off_bottom, threshold: float):
    """Labels (int8) of irregular cells from their long-run intervals, and which are decided.

    ``stick`` and ``off_bottom`` are (mean, half-width) pairs of arrays (P,) of the
    stick and off-bottom fractions. A cell sticks (bounces) where its interval lies above
    ``threshold`` (``statistics.event_threshold``), does not where it lies below; where an
    interval holds the threshold the label is undecided, and the cell keeps the label of
    its first run's window (``decided`` False: the map flags it undetermined).
    """
    labels = np.full(np.shape(stick[0]), OSCILLATING, np.int8)
    decided = np.ones(labels.shape, bool)
    events = []
    for mean, half in (stick, off_bottom):
        with np.errstate(invalid="ignore"):
            above, below = mean - half > threshold, mean + half < threshold
        decided &= above | below
        events.append(above)
    labels[events[1]] = BIT_BOUNCE
    labels[events[0]] = STICK_SLIP
    labels[events[0] & events[1]] = STICK_SLIP_AND_BIT_BOUNCE
    return labels, decided
