"""The arrays a kernel reads and writes: indices of its parameters, flags and metrics.

Parameters travel in the float array ``par`` (the drill string, the stationary state
and the solver; the bit-rock law's own constants travel in an array of the law's) and
the integer array ``opt``, indexed by the constants below; the metrics are written at
the indices of the one table of outputs (``drillsweep/outputs.py``).
"""

from ..outputs import METRIC_INDEX, STATUS_NAMES

# ---- float parameters ----------------------------------------------------------------
P_MASS, P_INERTIA, P_CA, P_CT, P_KA, P_KT = 0, 1, 2, 3, 4, 5
P_W0, P_V0, P_OMEGA0, P_PHI0, P_BLADES, P_DT, P_KICK = 6, 7, 8, 9, 10, 11, 12
P_NODE_SPACING, P_EARLY_TOL, P_ITER_TOL, P_AXIAL_KICK = 13, 14, 15, 16
P_INV_MASS, P_INV_INERTIA, P_NODES_PER_RAD = 17, 18, 19  # 1/M, 1/I, 1/node spacing
P_REST_PROPORTIONAL = 20  # 1: friction torque at axial rest α T_f; 0: the full T_f
P_SETTLE_TOL, P_SETTLE_FRACTION_TOL = 21, 22  # tolerances of the settled-motion stop
# the statistics stop's interval half-widths: of a time fraction, and of a mean relative
P_STATS_FRACTION_TOL, P_STATS_RELATIVE_TOL = 23, 24
# the stick and loss-of-contact fractions' intervals must also clear this (0: they need not)
P_STATS_THRESHOLD = 25
N_PAR = 26

# ---- integer options -------------------------------------------------------------------
O_STEPS, O_WINDOW, O_EARLY, O_MAX_ITER, O_CHECK = range(5)
O_SETTLE, O_SETTLE_HALF, O_SETTLE_CHECKS = 5, 6, 7  # on/off, blocks per half, checks in a row
O_COARSE = 8  # steps of dt one coarse step spans in smooth phases (1: none)
O_COARSE_AFTER_EVENTS = 9  # 1: higher-order coarse steps after the first contact event too
# the statistics stop (statistics.intervals_within): on/off, blocks per batch, blocks of
# the transient left out, batches it needs at least
O_STATS, O_STATS_BATCH, O_STATS_SKIP, O_STATS_MIN = 10, 11, 12, 13
N_OPT = 14

# ---- status codes (names and meanings in outputs.STATUSES) --------------------------------
OK, NONFINITE, OUT_OF_RANGE, DELAY_NOT_FOUND = range(4)
assert len(STATUS_NAMES) == 4

# ---- what a law's kernel functions return (laws/base.py) --------------------------------
# ``switching``: the Heaviside and sign factors of eqs. 7-8 that act
BR_CUT_TORQUE, BR_FRICTION_TORQUE, BR_CUT_WEIGHT, BR_FRICTION_WEIGHT = range(4)
# ``holding_limits``: what the rock resists on a bit at rest (torques forward and
# backward, the cutting weight, the largest wear-flat reaction W_f)
LIM_FORWARD, LIM_BACKWARD, LIM_CUT_WEIGHT, LIM_FLATS = range(4)

# ---- per-step flags ----------------------------------------------------------------------
F_STICK, F_REST, F_LOOSE = 1, 2, 4

# ---- statistics of one check interval (a block), the settled-motion stop's record ------------
B_SPEED_MIN, B_SPEED_MAX, B_SPEED_SUM = 0, 1, 2
B_DEPTH_MIN, B_DEPTH_MAX, B_DEPTH_SUM = 3, 4, 5
B_VEL_MIN, B_VEL_MAX, B_VEL_SUM = 6, 7, 8
B_STICK, B_REST, B_LOOSE = 9, 10, 11  # steps in stick, at axial rest, out of contact
B_STICK_IN, B_REST_IN, B_LOOSE_IN, B_COUNT = 12, 13, 14, 15  # entries into each; steps
N_BLOCK = 16

# ---- metrics: indices from the table of outputs --------------------------------------------
M_STEPS = METRIC_INDEX["steps"]
M_TIME = METRIC_INDEX["time_end"]
M_SPEED_MIN = METRIC_INDEX["rotation_speed_min"]
M_SPEED_MAX = METRIC_INDEX["rotation_speed_max"]
M_SPEED_MEAN = METRIC_INDEX["rotation_speed_mean"]
M_VEL_MIN = METRIC_INDEX["axial_velocity_min"]
M_VEL_MAX = METRIC_INDEX["axial_velocity_max"]
M_VEL_MEAN = METRIC_INDEX["axial_velocity_mean"]
M_DEPTH_MIN = METRIC_INDEX["depth_of_cut_min"]
M_DEPTH_MAX = METRIC_INDEX["depth_of_cut_max"]
M_DEPTH_MEAN = METRIC_INDEX["depth_of_cut_mean"]
M_STICK_FRACTION = METRIC_INDEX["stick_fraction"]
M_REST_FRACTION = METRIC_INDEX["rest_fraction"]
M_LOOSE_FRACTION = METRIC_INDEX["loose_fraction"]
M_STICK_EVENTS = METRIC_INDEX["stick_events"]
M_BOUNCE_EVENTS = METRIC_INDEX["bounce_events"]
M_DEVIATION_FIRST = METRIC_INDEX["deviation_first_half"]
M_DEVIATION_SECOND = METRIC_INDEX["deviation_second_half"]
M_PENETRATION_RATE = METRIC_INDEX["penetration_rate"]
M_EARLY_STOP = METRIC_INDEX["early_stop"]
M_BACKWARD_FRACTION = METRIC_INDEX["backward_fraction"]
M_MAX_LAG = METRIC_INDEX["max_delay"]
M_EVALUATIONS = METRIC_INDEX["force_evaluations_per_step"]
M_WINDOW = METRIC_INDEX["window_length"]
M_D0 = METRIC_INDEX["stationary_depth_of_cut"]
M_COARSE = METRIC_INDEX["coarse_fraction"]
M_SPEED_P01 = METRIC_INDEX["rotation_speed_p01"]
M_SPEED_P99 = METRIC_INDEX["rotation_speed_p99"]
M_SEVERITY = METRIC_INDEX["stick_slip_severity"]
# every metric has its index here (tests/test_outputs.py checks it)
