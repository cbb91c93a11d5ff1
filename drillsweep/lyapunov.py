"""The largest finite-time Lyapunov exponent of a cell, from twin trajectories.

Two runs that differ only by a relative change ``δ`` of the kick (eq. 22) are compared
state by state; their distance, with each coordinate scaled by its stationary value,

    δ(t) = sqrt(((Φ̇_b − Φ̇_a) / Ω0)² + ((d_b − d_a) / d0)²),

grows as exp(λ t) on a chaotic motion, stays of the order of δ(0) on a limit cycle (a
shift of phase along the orbit) and dies out towards stationary drilling. The exponent
is the slope of a least-squares line through ln δ(t) over the horizon, or up to the time
δ first reaches ``ceiling`` (the end of the linear range: beyond it the twins are two
motions, no longer a perturbation of one).

Reading of Benettin's method (Benettin et al., Meccanica 15, 1980): it renormalises the
separation back to δ(0) whenever it leaves the linear range, to average the growth over
horizons longer than the linear range lasts. Here the twins start 1e-10 apart and the
ceiling is 1e-3, so the linear range spans ln(1e7) ≈ 16 e-foldings, which covers the
stated horizon (40 s by default) for every exponent below 0.4 1/s, and stops the fit at
16/λ seconds for faster ones; no renormalisation is needed inside it. A run restarted
from a rescaled state of the delay system (the bottom-hole surface included) would give
the longer average; the kernel starts every run from uniform drilling, so that reading
is left for when it does not.
"""

import numpy as np

CEILING = 1e-3  # the separation at which the linear range ends
EVERY = 10  # the fit reads every EVERY-th state (ln δ varies over many steps)


def separation(a: dict, b: dict, rotation_speed: float, depth_of_cut: float) -> np.ndarray:
    """δ(t) of two runs' histories (``Simulator.histories``) over their common length."""
    n = min(a["rotation_speed"].size, b["rotation_speed"].size)
    ds = (b["rotation_speed"][:n] - a["rotation_speed"][:n]) / rotation_speed
    dd = (b["depth_of_cut"][:n] - a["depth_of_cut"][:n]) / depth_of_cut
    return np.sqrt(ds * ds + dd * dd)


def exponent(distance: np.ndarray, dt: float, ceiling: float = CEILING) -> tuple[float, float]:
    """(λ [1/s], the span of the fit [s]) from the separation δ (n,) of twins at steps of
    ``dt``: the least-squares slope of ln δ up to the first state above ``ceiling``."""
    distance = np.asarray(distance, dtype=float)
    above = np.flatnonzero(distance > ceiling)
    end = int(above[0]) if above.size else distance.size - 1
    picked = np.arange(0, end + 1, EVERY)
    if picked[-1] != end:
        picked = np.append(picked, end)
    if picked.size < 3:
        return np.nan, end * dt
    t = picked * dt
    log_distance = np.log(np.maximum(distance[picked], 1e-300))
    slope = np.polyfit(t, log_distance, 1)[0]
    return float(slope), end * dt
