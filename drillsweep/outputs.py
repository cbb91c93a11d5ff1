"""Every output of a run, declared once: the metrics, the labels and the kernel statuses.

The kernel writes the metrics of a run into a float array at the indices of ``METRICS``;
``simulate()`` names them and gives their units; the map builder turns the ones with a
``map_variable`` into variables of the map; the labels, their codes, the rule each stands
for and the colour it is drawn in are ``LABELS``; the kernel's status codes are
``STATUSES``. Adding a metric or a label is one entry here (and, for a metric, its
computation in ``numerics/statistics.py``); ``tests/test_outputs.py`` checks that every
reader agrees with this table.
"""

from dataclasses import dataclass


@dataclass(frozen=True)
class Metric:
    """One number the kernel reports per run (over the evaluation window unless said)."""

    name: str
    unit: str
    long_name: str
    map_variable: bool = False  # stored as a map variable of the same name


# when the bit is out of contact (``numerics.contacts.in_contact`` false), in the long
# names of the time fraction and of a trajectory's flag
OUT_OF_CONTACT = "out of contact (d < 0, or d = 0 not at rest)"
LOOSE_FRACTION = f"time fraction {OUT_OF_CONTACT}"
METRICS = (
    Metric("steps", "1", "time steps taken", map_variable=True),
    Metric("time_end", "s", "simulated time at the end of the run"),
    Metric("rotation_speed_min", "rad/s", "minimum bit rotation speed"),
    Metric("rotation_speed_max", "rad/s", "maximum bit rotation speed"),
    Metric("rotation_speed_mean", "rad/s", "mean bit rotation speed", map_variable=True),
    Metric("axial_velocity_min", "m/s", "minimum bit axial velocity"),
    Metric("axial_velocity_max", "m/s", "maximum bit axial velocity"),
    Metric("axial_velocity_mean", "m/s", "mean bit axial velocity"),
    Metric("depth_of_cut_min", "m", "minimum depth of cut per revolution"),
    Metric("depth_of_cut_max", "m", "maximum depth of cut per revolution"),
    Metric("depth_of_cut_mean", "m", "mean depth of cut per revolution", map_variable=True),
    Metric("stick_fraction", "1", "time fraction in torsional stick", map_variable=True),
    Metric("rest_fraction", "1", "time fraction axially at rest", map_variable=True),
    Metric("loose_fraction", "1", LOOSE_FRACTION),
    Metric("stick_events", "1", "number of entries into torsional stick"),
    Metric("bounce_events", "1", "number of losses of contact"),
    Metric(
        "deviation_first_half",
        "1",
        "max relative deviation from stationary drilling, first half of the window",
        map_variable=True,  # with the second half's, the decay rate the labels read
    ),
    Metric(
        "deviation_second_half",
        "1",
        "max relative deviation from stationary drilling, second half of the window",
    ),
    Metric(
        "penetration_rate",
        "m/s",
        "mean rate of penetration (deepening of the hole)",
        map_variable=True,
    ),
    Metric(
        "early_stop",
        "1",
        "0: the run went to its end; 1: it stopped early, the perturbation died out; "
        "2: it stopped early, the motion settled; 3: it stopped early, the intervals of its "
        "statistics were narrow enough (solver.statistics_stop)",
    ),
    Metric("backward_fraction", "1", "time fraction turning backward"),
    Metric("max_delay", "s", "longest delay t_n met in the run (delay formulation)"),
    Metric("force_evaluations_per_step", "1", "bit-rock force evaluations per step"),
    Metric("window_length", "s", "length of the evaluation window"),
    Metric("stationary_depth_of_cut", "m", "depth of cut per revolution d0 of stationary drilling"),
    Metric("coarse_fraction", "1", "time fraction of the run advanced by coarse steps"),
    # robust amplitudes: a window's extremes of a chaotic motion grow with its length,
    # its percentiles do not (drillsweep/batch_means.py takes the same over long runs)
    Metric("rotation_speed_p01", "rad/s", "1st percentile of the bit rotation speed"),
    Metric("rotation_speed_p99", "rad/s", "99th percentile of the bit rotation speed"),
    Metric(
        "stick_slip_severity",
        "1",
        "stick-slip severity (p99 - p1) / (2 mean) of the bit rotation speed",
        map_variable=True,
    ),
)
METRIC_INDEX = {metric.name: k for k, metric in enumerate(METRICS)}
METRIC_NAMES = tuple(metric.name for metric in METRICS)
METRIC_UNITS = {metric.name: metric.unit for metric in METRICS}
N_METRICS = len(METRICS)

# map variables that are half the range of two metrics: (name, max, min, units, long_name)
HALF_RANGES = (
    (
        "rotation_speed_amplitude",
        "rotation_speed_max",
        "rotation_speed_min",
        "rad/s",
        "half the peak-to-peak bit rotation speed over the evaluation window",
    ),
    (
        "depth_of_cut_amplitude",
        "depth_of_cut_max",
        "depth_of_cut_min",
        "m",
        "half the peak-to-peak depth of cut per revolution over the evaluation window",
    ),
)
# map variables under another name than their metric: map name -> (metric, long name)
RENAMED = {
    "bounce_fraction": ("loose_fraction", LOOSE_FRACTION),
    "residual_deviation": (
        "deviation_second_half",
        "max relative deviation from stationary drilling, second half of the window",
    ),
}


@dataclass(frozen=True)
class Label:
    """One motion state a run is classified as (``labels.classify`` applies the rules)."""

    name: str
    colour: str
    definition: str


LABELS = (
    Label(
        "stationary",
        "#4daf4a",
        "neither stick nor bounce, and the deviation from stationary drilling over the "
        "second half of the window is at most the stationary tolerance",
    ),
    Label(
        "oscillating",
        "#ffd92f",
        "neither stick nor bounce, and a larger relative vibration remains",
    ),
    Label("stick_slip", "#377eb8", "the bit was torsionally stuck at some time in the window"),
    Label(
        "bit_bounce",
        "#e41a1c",
        "the bit lifted off the rock by more than the bounce tolerance times d0",
    ),
    Label("stick_slip_and_bit_bounce", "#984ea3", "both stick and bounce in the window"),
    Label("failed", "#000000", "the kernel returned a non-zero status"),
)
LABEL_NAMES = tuple(label.name for label in LABELS)
LABEL_CODES = {name: code for code, name in enumerate(LABEL_NAMES)}
LABEL_COLOURS = {label.name: label.colour for label in LABELS}

# kernel status codes: (name, meaning); the code is the position
STATUSES = (
    ("ok", "the run finished"),
    ("nonfinite", "the state became NaN or infinite"),
    ("out_of_range", "the state left the kernel's valid range (|Φ̇| > 1000 Ω0, say)"),
    ("delay_not_found", "eq. 5 has no solution on the history (runaway backward rotation)"),
)
STATUS_NAMES = tuple(name for name, _ in STATUSES)
