"""Long-run statistics of a stored run: batch means and their confidence intervals.

A chaotic motion's answer is a time average with its uncertainty, not one window of it.
The run after its transient is cut into batches of equal length; once a batch outlasts
the motion's correlation time, the batch means are nearly independent, and their spread
gives the long-run mean a 95 % interval, t(n−1) s/√n over n batches (the method of batch
means; Flegal & Jones, Ann. Statist. 38, 2010). The kernel's statistics stop
(``numerics/statistics.py``) uses the same intervals of its fractions and means.

Amplitudes are percentiles, not a window's extremes: the extremes of a chaotic motion
grow with the length of the record and never converge. Each batch gives its 1st and 99th
percentile of the rotation speed and of the depth of cut, and the stick-slip severity of
the bit speed, (p99 − p1) / (2 × mean); the literature takes the same form with the
extremes, (max − min) / (2 × mean).
"""

import numpy as np

from .numerics.jit import from_python
from .numerics.layout import F_LOOSE, F_REST, F_STICK
from .numerics.statistics import MIN_BATCHES, t_quantile

_T_QUANTILE = from_python(t_quantile)

# the long-run quantities: name, unit, long name (the map's long_run_<name> variables)
QUANTITIES = (
    ("stick_fraction", "1", "time fraction torsionally stuck"),
    ("rest_fraction", "1", "time fraction axially at rest"),
    ("off_bottom_fraction", "1", "time fraction with the bit off the rock"),
    ("penetration_rate", "m/s", "mean rate of penetration"),
    ("rotation_speed_mean", "rad/s", "mean bit rotation speed"),
    ("rotation_speed_p01", "rad/s", "1st percentile of the bit rotation speed"),
    ("rotation_speed_p99", "rad/s", "99th percentile of the bit rotation speed"),
    ("depth_of_cut_p01", "m", "1st percentile of the depth of cut"),
    ("depth_of_cut_p99", "m", "99th percentile of the depth of cut"),
    ("stick_slip_severity", "1", "stick-slip severity (p99 - p1) / (2 mean) of the bit speed"),
)
QUANTITY_NAMES = tuple(name for name, _, _ in QUANTITIES)
FRACTIONS = QUANTITY_NAMES[:3]
# the quantities whose intervals the statistics stop narrows (numerics/statistics.py):
# the others' are reported, and at 2 000 s the percentiles' are still ±10-40 %
STOPPING = (*FRACTIONS, "rotation_speed_mean")
# the shares of batches in which an event occurs: stick, and a bounce (a clearance above
# solver.bounce_tolerance d0, the rule of the window labels)
SHARES = ("stick_batch_share", "bounce_batch_share")


def interval(values) -> tuple[float, float]:
    """(mean, half-width of its 95 % interval) of per-batch values (n,): t(n−1) s/√n;
    the half-width is infinite for fewer than ``MIN_BATCHES`` batches."""
    values = np.asarray(values, dtype=float)
    n = values.size
    if n == 0:
        return np.nan, np.inf
    mean = float(values.mean())
    if n < MIN_BATCHES:
        return mean, np.inf
    return mean, float(_T_QUANTILE(n - 1.0) * values.std(ddof=1) / np.sqrt(n))


def batches(histories: dict, dt: float, batch_steps: int, skip_steps: int, clearance: float):
    """Per-batch values (n,) of every quantity and share, from the stored histories of
    one run (``Simulator.histories``): the batches of ``batch_steps`` states after the
    first ``skip_steps`` steps (the states skip+1, ..., as the kernel's check intervals
    count them). ``clearance`` [m] is the loss of contact that counts as a bounce."""
    n_states = histories["flags"].size - 1 - skip_steps
    n = max(0, n_states // batch_steps)
    sl = slice(skip_steps + 1, skip_steps + 1 + n * batch_steps)

    def cut(values):
        return values[sl].reshape(n, batch_steps)

    flags = cut(histories["flags"]).astype(np.int64)
    speed, depth = cut(histories["rotation_speed"]), cut(histories["depth_of_cut"])
    out = {
        "stick_fraction": (flags & F_STICK).astype(bool).mean(axis=1),
        "rest_fraction": (flags & F_REST).astype(bool).mean(axis=1),
        "off_bottom_fraction": (flags & F_LOOSE).astype(bool).mean(axis=1),
        "rotation_speed_mean": speed.mean(axis=1),
        "depth_of_cut_mean": depth.mean(axis=1),  # not a quantity (its interval is wide)
    }
    if n:
        for name, values in (("rotation_speed", speed), ("depth_of_cut", depth)):
            low, high = np.percentile(values, [1.0, 99.0], axis=1)
            out[f"{name}_p01"], out[f"{name}_p99"] = low, high
        # the hole's depth is the deepest the bit has been (window_statistics says why)
        hole = np.maximum.accumulate(histories["bit_position"])
        edges = hole[skip_steps + np.arange(n + 1) * batch_steps]
        out["penetration_rate"] = np.diff(edges) / (batch_steps * dt)
    else:
        empty = np.empty(0)
        for name in QUANTITY_NAMES[3:]:
            out.setdefault(name, empty)
    with np.errstate(invalid="ignore", divide="ignore"):
        out["stick_slip_severity"] = (out["rotation_speed_p99"] - out["rotation_speed_p01"]) / (
            2.0 * out["rotation_speed_mean"]
        )
    out["stick_batch_share"] = (flags & F_STICK).any(axis=1).astype(float)
    out["bounce_batch_share"] = (depth < -clearance).any(axis=1).astype(float)
    return out


def converged(intervals: dict, fraction_tolerance: float, relative_tolerance: float) -> bool:
    """Whether the intervals of the quantities the statistics stop narrows (``STOPPING``)
    are narrow enough, by its rule: a fraction's half-width within
    ``fraction_tolerance``, the mean rotation speed's within ``relative_tolerance`` of its
    magnitude."""
    for name in STOPPING:
        mean, half = intervals[name]
        limit = fraction_tolerance if name in FRACTIONS else relative_tolerance * abs(mean)
        if not half <= limit:
            return False
    return True
