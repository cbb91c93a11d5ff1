"""What a run reports: window statistics over its end, and the early-stop test.

Early stop: once no stick and no loss of contact has occurred, and the largest relative
deviation from stationary drilling over each of the last ``EARLY_STOP_BLOCKS`` check
intervals has fallen from one interval to the next, the last below the early-stop
tolerance, the run stops; its statistics then cover those intervals.
"""

from numba import njit

from .layout import (
    F_LOOSE,
    F_REST,
    F_STICK,
    M_BACKWARD_FRACTION,
    M_BOUNCE_EVENTS,
    M_DEPTH_MAX,
    M_DEPTH_MEAN,
    M_DEPTH_MIN,
    M_DEVIATION_FIRST,
    M_DEVIATION_SECOND,
    M_LOOSE_FRACTION,
    M_PENETRATION_RATE,
    M_REST_FRACTION,
    M_SPEED_MAX,
    M_SPEED_MEAN,
    M_SPEED_MIN,
    M_STICK_EVENTS,
    M_STICK_FRACTION,
    M_VEL_MAX,
    M_VEL_MEAN,
    M_VEL_MIN,
    P_DT,
    P_OMEGA0,
)

CONTRACT = {"contract"}  # the one fast-math flag the kernel uses (numerics/kernel.py)
EARLY_STOP_BLOCKS = 3


@njit(inline="always", error_model="numpy")
def start_watch(check):
    """State of the early-stop test: (steps to the next test, last interval's maximum,
    this interval's maximum, intervals in a row with a falling maximum)."""
    return check, 1e300, 0.0, 0


@njit(inline="always", error_model="numpy")
def watch(state, deviation, check, early_stop, events, tolerance):
    """Take one step's deviation; returns (state, whether the run stops here)."""
    to_check, previous_block, block_max, decaying_blocks = state
    if deviation > block_max:
        block_max = deviation
    to_check -= 1
    stop = False
    if to_check == 0:
        to_check = check
        decaying_blocks = decaying_blocks + 1 if block_max < previous_block else 0
        if (
            early_stop
            and events == 0
            and decaying_blocks >= EARLY_STOP_BLOCKS
            and block_max < tolerance
        ):
            stop = True
        else:
            previous_block = block_max
            block_max = 0.0
    return (to_check, previous_block, block_max, decaying_blocks), stop


@njit(error_model="numpy", _nrt=False, fastmath=CONTRACT)
def window_statistics(par, window, n_end, pos, vel, spd, dep, flags, d0, metrics):
    """Extremes, means, time fractions and event counts over the last ``window`` steps."""
    start = max(0, n_end - window)
    middle = (start + n_end) // 2
    omega0 = par[P_OMEGA0]
    count = n_end - start + 1
    s_min, s_max, s_sum = 1e300, -1e300, 0.0
    v_min, v_max, v_sum = 1e300, -1e300, 0.0
    d_min, d_max, d_sum = 1e300, -1e300, 0.0
    n_stick, n_rest, n_loose, n_back = 0, 0, 0, 0
    stick_events, bounce_events = 0, 0
    dev_first, dev_second = 0.0, 0.0
    # the hole's depth is the deepest the bit has been: every angle it turns at carries a
    # blade, which lowers the bottom-hole surface there to the bit's position
    hole_start = pos[0]
    for k in range(start + 1):
        hole_start = max(hole_start, pos[k])
    hole = hole_start
    for k in range(start, n_end + 1):
        hole = max(hole, pos[k])
        s, v, d, f = spd[k], vel[k], dep[k], flags[k]
        s_min, s_max, s_sum = min(s_min, s), max(s_max, s), s_sum + s
        v_min, v_max, v_sum = min(v_min, v), max(v_max, v), v_sum + v
        d_min, d_max, d_sum = min(d_min, d), max(d_max, d), d_sum + d
        if f & F_STICK:
            n_stick += 1
        if f & F_REST:
            n_rest += 1
        if f & F_LOOSE:
            n_loose += 1
        if s < 0.0:
            n_back += 1
        if k > start:
            if f & F_STICK and not flags[k - 1] & F_STICK:
                stick_events += 1
            if f & F_LOOSE and not flags[k - 1] & F_LOOSE:
                bounce_events += 1
        deviation = max(abs(s - omega0) / omega0, abs(d - d0) / d0)
        if k <= middle:
            dev_first = max(dev_first, deviation)
        else:
            dev_second = max(dev_second, deviation)
    metrics[M_SPEED_MIN], metrics[M_SPEED_MAX], metrics[M_SPEED_MEAN] = s_min, s_max, s_sum / count
    metrics[M_VEL_MIN], metrics[M_VEL_MAX], metrics[M_VEL_MEAN] = v_min, v_max, v_sum / count
    metrics[M_DEPTH_MIN], metrics[M_DEPTH_MAX], metrics[M_DEPTH_MEAN] = d_min, d_max, d_sum / count
    metrics[M_STICK_FRACTION] = n_stick / count
    metrics[M_REST_FRACTION] = n_rest / count
    metrics[M_LOOSE_FRACTION] = n_loose / count
    metrics[M_BACKWARD_FRACTION] = n_back / count
    metrics[M_STICK_EVENTS] = stick_events
    metrics[M_BOUNCE_EVENTS] = bounce_events
    metrics[M_DEVIATION_FIRST] = dev_first
    metrics[M_DEVIATION_SECOND] = dev_second
    span = (n_end - start) * par[P_DT]
    # the rate at which the hole deepens (never negative); the bit's own mean velocity,
    # which a window ending in a bounce makes negative, is axial_velocity_mean
    metrics[M_PENETRATION_RATE] = (hole - hole_start) / span if span > 0 else 0.0
