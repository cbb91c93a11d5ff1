"""What a run reports: window statistics over its end, and the two early-stop tests.

Early stop of a perturbation that dies out: once no stick and no loss of contact has
occurred, and the largest relative deviation from stationary drilling over each of the
last ``EARLY_STOP_BLOCKS`` check intervals has fallen from one interval to the next, the
last below the early-stop tolerance, the run stops; its statistics then cover those
intervals. Early stop of a settled motion: below.
"""

import numpy as np

from .jit import FIRST, cold, leaf, part
from .layout import (
    B_COUNT,
    B_DEPTH_MAX,
    B_DEPTH_MIN,
    B_DEPTH_SUM,
    B_LOOSE,
    B_LOOSE_IN,
    B_REST,
    B_REST_IN,
    B_SPEED_MAX,
    B_SPEED_MIN,
    B_SPEED_SUM,
    B_STICK,
    B_STICK_IN,
    B_VEL_MAX,
    B_VEL_MIN,
    B_VEL_SUM,
    F_LOOSE,
    F_REST,
    F_STICK,
    M_BACKWARD_FRACTION,
    M_BOUNCE_EVENTS,
    M_COARSE,
    M_D0,
    M_DEPTH_MAX,
    M_DEPTH_MEAN,
    M_DEPTH_MIN,
    M_DEVIATION_FIRST,
    M_DEVIATION_SECOND,
    M_EARLY_STOP,
    M_EVALUATIONS,
    M_LOOSE_FRACTION,
    M_MAX_LAG,
    M_PENETRATION_RATE,
    M_REST_FRACTION,
    M_SEVERITY,
    M_SPEED_MAX,
    M_SPEED_MEAN,
    M_SPEED_MIN,
    M_SPEED_P01,
    M_SPEED_P99,
    M_STEPS,
    M_STICK_EVENTS,
    M_STICK_FRACTION,
    M_TIME,
    M_VEL_MAX,
    M_VEL_MEAN,
    M_VEL_MIN,
    M_WINDOW,
    O_CHECK,
    O_SETTLE,
    O_SETTLE_CHECKS,
    O_SETTLE_HALF,
    O_STATS,
    O_STATS_BATCH,
    O_STATS_MIN,
    O_STATS_SKIP,
    OK,
    P_DT,
    P_EARLY_TOL,
    P_OMEGA0,
    P_SETTLE_FRACTION_TOL,
    P_SETTLE_TOL,
    P_STATS_FRACTION_TOL,
    P_STATS_RELATIVE_TOL,
    P_STATS_THRESHOLD,
    P_V0,
)

EARLY_STOP_BLOCKS = 3


@leaf
def start_watch():
    """State of the early-stop test: (last interval's maximum deviation, intervals in a row
    with a falling maximum, entries into stick or out of contact so far)."""
    return 1e300, FIRST, FIRST


@part
def watch(state, acc, omega0, d0, inv_omega0, inv_d0, tolerance):
    """Take one check interval's statistics (``accumulate``); returns (state, whether the
    run stops here).

    The interval's largest deviation max(|Φ̇ − Ω0|/Ω0, |d − d0|/d0) is taken from its
    extremes, the largest of max − Ω0 and Ω0 − min: rounding is monotonic, so this is
    the largest of the per-state deviations to the last bit.
    """
    previous_block, decaying_blocks, events = state
    deviation_speed = max(acc[B_SPEED_MAX] - omega0, omega0 - acc[B_SPEED_MIN]) * inv_omega0
    deviation_depth = max(acc[B_DEPTH_MAX] - d0, d0 - acc[B_DEPTH_MIN]) * inv_d0
    block_max = max(deviation_speed, deviation_depth)
    events += acc[B_STICK_IN] + acc[B_LOOSE_IN]  # entries into stick, out of contact
    decaying_blocks = decaying_blocks + 1 if block_max < previous_block else 0
    stop = events == 0 and decaying_blocks >= EARLY_STOP_BLOCKS and block_max < tolerance
    return (block_max, decaying_blocks, events), stop


@part
def select(values, n, k):
    """Reorder ``values[:n]`` in place so that ``values[k]`` is its k-th smallest (from 0)
    and none after it is smaller: Hoare's selection (quickselect), median-of-three pivots,
    linear in n on average and allocating nothing."""
    low, high = 0, n - 1
    while high > low:
        middle = (low + high) // 2
        a, b, c = values[low], values[middle], values[high]
        pivot = max(min(a, b), min(max(a, b), c))
        i, j = low, high
        while i <= j:
            while values[i] < pivot:
                i += 1
            while values[j] > pivot:
                j -= 1
            if i <= j:
                values[i], values[j] = values[j], values[i]
                i += 1
                j -= 1
        if k <= j:
            high = j
        elif k >= i:
            low = i
        else:
            return


@part
def percentile(values, n, q):
    """The ``q``-th percentile of ``values[:n]`` by numpy's default (linear) rule: at the
    fractional rank (n − 1) q/100 between the order statistics either side; reorders
    ``values[:n]``."""
    rank = (n - 1) * q / 100.0
    low = int(np.floor(rank))
    select(values, n, low)
    below, above = values[low], values[low]
    if low + 1 < n:
        above = values[low + 1]
        for k in range(low + 2, n):
            above = min(above, values[k])
    return below + (rank - low) * (above - below)


@cold
def window_statistics(par, window, n_end, pos, vel, spd, dep, flags, d0, scratch, metrics):
    """Extremes, percentiles, means, time fractions and event counts over the last
    ``window`` steps (``scratch``: room for the window's states, which the percentiles
    reorder; NaN where it has too little)."""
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
    # robust amplitudes, as drillsweep/batch_means.py takes them (numpy's linear rule)
    p01, p99 = np.nan, np.nan
    if count <= scratch.size:
        for k in range(count):  # an element copy: a slice's may allocate (no runtime)
            scratch[k] = spd[start + k]
        p01, p99 = percentile(scratch, count, 1.0), percentile(scratch, count, 99.0)
    metrics[M_SPEED_P01], metrics[M_SPEED_P99] = p01, p99
    mean = s_sum / count
    metrics[M_SEVERITY] = (p99 - p01) / (2.0 * mean) if mean != 0.0 else np.inf
    span = (n_end - start) * par[P_DT]
    # the rate at which the hole deepens (never negative); the bit's own mean velocity,
    # which a window ending in a bounce makes negative, is axial_velocity_mean
    metrics[M_PENETRATION_RATE] = (hole - hole_start) / span if span > 0 else 0.0


# ---- the settled-motion stop ------------------------------------------------------------
# A run that neither dies out nor ends in its first half-windows is a motion of its own:
# a limit cycle, stick-slip, bit-bounce, or a wandering motion. The kernel accumulates the
# statistics of every check interval (a block) as it steps (``accumulate``); once
# two half-windows of blocks lie behind it, it compares them (``settled``). When their
# extremes agree so closely that the drift from one half to the next, continued to the
# end of the run, stays within the tolerance, and their means and time fractions agree
# within theirs, for ``settle_checks`` checks in a row, the motion has settled: the run
# stops, and its window statistics cover the last window, as at the end of a full run.


@leaf
def start_block():
    """Empty statistics of a block: the extremes and sums of Φ̇, d and U̇, then the steps
    in stick, at rest and loose, the entries into each, and the steps (``layout.B_*``)."""
    return (
        1e300, -1e300, 0.0, 1e300, -1e300, 0.0, 1e300, -1e300, 0.0,
        FIRST, FIRST, FIRST, FIRST, FIRST, FIRST, FIRST,
    )  # fmt: skip


@leaf
def accumulate(acc, s, d, v, f, before):
    """The block's statistics with one more state (Φ̇, d, U̇, flags; flags of the state
    before). Taken in the step loop, where these independent operations cost next to
    nothing beside the step's chain of dependent ones."""
    (s_min, s_max, s_sum, d_min, d_max, d_sum, v_min, v_max, v_sum,
     n_stick, n_rest, n_loose, in_stick, in_rest, in_loose, count) = acc  # fmt: skip
    entered = f & ~before
    return (
        min(s_min, s), max(s_max, s), s_sum + s, min(d_min, d), max(d_max, d), d_sum + d,
        min(v_min, v), max(v_max, v), v_sum + v,
        n_stick + (f & F_STICK), n_rest + ((f & F_REST) >> 1), n_loose + ((f & F_LOOSE) >> 2),
        in_stick + (entered & F_STICK), in_rest + ((entered & F_REST) >> 1),
        in_loose + ((entered & F_LOOSE) >> 2), count + 1,
    )  # fmt: skip


@leaf
def store_block(blocks, b, acc):
    """Write a block's statistics into ``blocks[b]``."""
    row = blocks[b]  # acc is in the order of layout.B_* (tests/test_kernel.py checks it)
    row[0], row[1], row[2], row[3] = acc[0], acc[1], acc[2], acc[3]
    row[4], row[5], row[6], row[7] = acc[4], acc[5], acc[6], acc[7]
    row[8], row[9], row[10], row[11] = acc[8], acc[9], acc[10], acc[11]
    row[12], row[13], row[14], row[15] = acc[12], acc[13], acc[14], acc[15]


@cold
def record_block(blocks, b, first, last, vel, spd, dep, flags):
    """Statistics of the states first..last (inclusive, first > 0) into ``blocks[b]``: the
    kernel's accumulation, over stored histories."""
    acc = start_block()
    for k in range(first, last + 1):
        acc = accumulate(acc, spd[k], dep[k], vel[k], np.int64(flags[k]), np.int64(flags[k - 1]))
    store_block(blocks, b, acc)


@part
def _half(blocks, first, end):
    """Aggregate statistics of blocks first..end-1: extremes, means, time fractions."""
    s_min, s_max, s_sum = 1e300, -1e300, 0.0
    d_min, d_max, d_sum = 1e300, -1e300, 0.0
    v_min, v_max, v_sum = 1e300, -1e300, 0.0
    n_stick, n_rest, n_loose, count = 0.0, 0.0, 0.0, 0.0
    in_stick, in_rest, in_loose = 0.0, 0.0, 0.0
    for b in range(first, end):
        row = blocks[b]
        s_min, s_max = min(s_min, row[B_SPEED_MIN]), max(s_max, row[B_SPEED_MAX])
        d_min, d_max = min(d_min, row[B_DEPTH_MIN]), max(d_max, row[B_DEPTH_MAX])
        v_min, v_max = min(v_min, row[B_VEL_MIN]), max(v_max, row[B_VEL_MAX])
        s_sum += row[B_SPEED_SUM]
        d_sum += row[B_DEPTH_SUM]
        v_sum += row[B_VEL_SUM]
        n_stick += row[B_STICK]
        n_rest += row[B_REST]
        n_loose += row[B_LOOSE]
        in_stick += row[B_STICK_IN]
        in_rest += row[B_REST_IN]
        in_loose += row[B_LOOSE_IN]
        count += row[B_COUNT]
    return (
        s_min, s_max, s_sum / count, d_min, d_max, d_sum / count, v_min, v_max, v_sum / count,
        n_stick / count, n_rest / count, n_loose / count, in_stick, in_rest, in_loose,
    )  # fmt: skip


@cold
def settled(blocks, end, half, extrapolation, tol, fraction_tol):
    """Whether the halves ``end-2·half..end-half-1`` and ``end-half..end-1`` of the
    recorded blocks show one motion.

    Per variable (Φ̇, d, U̇), with r the larger of the halves' ranges: the extremes move
    by at most ``tol`` r / ``extrapolation`` (the number of half-windows left in the run,
    at least 1: the drift continued to the end of the run stays within ``tol`` r), the
    means by at most ``fraction_tol`` r; the stick, rest and loss-of-contact fractions
    by at most ``fraction_tol``, and each occurs in neither half or is entered at least
    twice in each (a bit that sticks once through a half is building up twist, not
    repeating a cycle).
    """
    a = _half(blocks, end - 2 * half, end - half)
    b = _half(blocks, end - half, end)
    for var in range(3):
        low, high, mean = 3 * var, 3 * var + 1, 3 * var + 2
        spread = max(a[high] - a[low], b[high] - b[low])
        if extrapolation * max(abs(a[low] - b[low]), abs(a[high] - b[high])) > tol * spread:
            return False
        if abs(a[mean] - b[mean]) > fraction_tol * spread:
            return False
    for k in range(9, 12):
        if abs(a[k] - b[k]) > fraction_tol:
            return False
        if (a[k] > 0.0 or b[k] > 0.0) and min(a[k + 3], b[k + 3]) < 2.0:
            return False
    return True


# ---- the statistics stop ----------------------------------------------------------------
# A long run of an irregular motion (drillsweep/irregular.py) is cut into batches of
# ``O_STATS_BATCH`` check intervals after a transient of ``O_STATS_SKIP``; the batch means
# of its stick, rest and loss-of-contact fractions and of its mean rotation speed are
# nearly independent draws once a batch outlasts the motion's correlation
# time, and their spread gives each long-run mean a confidence interval (batch means;
# Flegal & Jones, Ann. Statist. 38, 2010). The run stops once every interval's half-width
# is within its tolerance, with ``O_STATS_MIN`` batches at least, and (with a threshold
# ``P_STATS_THRESHOLD`` > 0) once the stick and loss-of-contact fractions' intervals lie
# wholly above or below it: an interval that holds the threshold leaves the cell's label
# undecided (labels.statistical_labels), and a longer run narrows it.


MIN_BATCHES = 6  # the fewest batches an interval is taken from (5 degrees of freedom)


@leaf
def t_quantile(dof):
    """The 97.5 % quantile of Student's t with ``dof`` degrees of freedom, by the
    Cornish-Fisher expansion about the normal's 1.95996 (Abramowitz & Stegun 26.7.5):
    0.9 % low at dof = 5, 0.16 % at 9, 0.02 % from 19 on; too low below 5, where no
    interval is taken (``MIN_BATCHES``)."""
    z = 1.959963984540054
    z3, z5 = z * z * z, z * z * z * z * z
    return z + (z3 + z) / (4.0 * dof) + (5.0 * z5 + 16.0 * z3 + 3.0 * z) / (96.0 * dof * dof)


@cold
def intervals_within(blocks, first, n_batches, batch, fraction_tol, relative_tol, threshold):
    """Whether the 95 % batch-means intervals of the blocks ``first..`` in ``n_batches``
    batches of ``batch`` blocks are narrow enough: the stick, rest and loss-of-contact
    fractions' half-widths within ``fraction_tol``, the mean rotation speed's within
    ``relative_tol`` of its magnitude; with ``threshold`` > 0, the stick and
    loss-of-contact fractions' intervals also wholly above or below ``threshold``. (Not
    the mean depth of cut: a bouncing bit's spikes of d after each landing leave its
    interval at ±15-50 % after 2 000 s; the rate of penetration is reported instead.)"""
    t = t_quantile(n_batches - 1.0)
    for column in range(4):
        total, squares = 0.0, 0.0
        for k in range(n_batches):
            value, count = 0.0, 0.0
            for b in range(first + k * batch, first + (k + 1) * batch):
                row = blocks[b]
                count += row[B_COUNT]
                if column == 0:
                    value += row[B_STICK]
                elif column == 1:
                    value += row[B_REST]
                elif column == 2:
                    value += row[B_LOOSE]
                else:
                    value += row[B_SPEED_SUM]
            value /= count
            total += value
            squares += value * value
        mean = total / n_batches
        variance = max(0.0, (squares - n_batches * mean * mean) / (n_batches - 1.0))
        half = t * np.sqrt(variance / n_batches)
        limit = fraction_tol if column < 3 else relative_tol * abs(mean)
        if half > limit:
            return False
        if threshold > 0.0 and column != 1:  # the label's events: decided?
            if not (mean - half > threshold or mean + half < threshold):
                return False
    return True


@cold
def end_of_block(par, opt, blocks, metrics, i, n_steps, window, watch_state, acc, block, agreeing):  # fmt: skip  # noqa: E501
    """The early stops at the end of a check interval (a block) that ends at stored step
    i: the interval's statistics taken by the perturbation's watch, then kept for the
    settled-motion test and the statistics stop. Returns (0, or 1 for a perturbation that
    died out, 2 for a motion that settled, 3 for statistics within their tolerances; the
    watch's state, a new block's statistics, the blocks kept,
    the settled checks in a row, the window of the statistics, in steps)."""
    omega0, d0 = par[P_OMEGA0], 2.0 * np.pi * par[P_V0] / par[P_OMEGA0]
    watch_state, stop = watch(
        watch_state, acc, omega0, d0, 1.0 / omega0, 1.0 / d0, par[P_EARLY_TOL]
    )
    if stop:
        metrics[M_EARLY_STOP] = 1.0
        return 1, watch_state, acc, block, agreeing, EARLY_STOP_BLOCKS * opt[O_CHECK]
    store_block(blocks, block, acc)
    block += 1
    batch, done = opt[O_STATS_BATCH], block - opt[O_STATS_SKIP]
    if opt[O_STATS] != 0 and done > 0 and done % batch == 0 and done >= opt[O_STATS_MIN] * batch:
        tolerances = par[P_STATS_FRACTION_TOL], par[P_STATS_RELATIVE_TOL], par[P_STATS_THRESHOLD]
        if intervals_within(blocks, opt[O_STATS_SKIP], done // batch, batch, *tolerances):
            metrics[M_EARLY_STOP] = 3.0
            return 3, watch_state, start_block(), block, agreeing, window
    half = opt[O_SETTLE_HALF]
    if opt[O_SETTLE] != 0 and block >= 2 * half and i >= window:
        left = max(1.0, (n_steps - i) * (1.0 / (half * opt[O_CHECK])))
        tolerances = par[P_SETTLE_TOL], par[P_SETTLE_FRACTION_TOL]
        agreeing = agreeing + 1 if settled(blocks, block, half, left, *tolerances) else 0
        if agreeing >= opt[O_SETTLE_CHECKS]:
            metrics[M_EARLY_STOP] = 2.0
            return 2, watch_state, start_block(), block, agreeing, window
    return 0, watch_state, start_block(), block, agreeing, window


@cold
def finish(par, window, n_end, status, max_lag, evaluations, coarse_stored, pos, vel, spd, dep, flags, scratch, metrics):  # fmt: skip  # noqa: E501
    """The run's metrics: its length and cost, and the window statistics of a run that
    ended without a numerical failure."""
    dt = par[P_DT]
    d0 = 2.0 * np.pi * par[P_V0] / par[P_OMEGA0]
    metrics[M_STEPS] = n_end
    metrics[M_WINDOW] = window * dt
    metrics[M_TIME] = n_end * dt
    metrics[M_MAX_LAG] = max_lag
    metrics[M_EVALUATIONS] = evaluations / max(n_end, 1)
    metrics[M_D0] = d0
    metrics[M_COARSE] = coarse_stored / max(n_end, 1)
    if status == OK:
        window_statistics(par, window, n_end, pos, vel, spd, dep, flags, d0, scratch, metrics)
