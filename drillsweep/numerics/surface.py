"""Depth of cut from the bottom-hole surface: d = n (U − surface(Φ)).

The bottom-hole surface is tracked as a function of bit angle over one blade sector
(all n blades are alike, so one sector describes the whole bottom). Nodes k = 0..M-1
sit at angles k Δθ modulo the sector; the surface is lowered to the bit's position only
where a blade passes deeper than it already is. The depth of cut is the bit's position
minus the surface at its current angle, which stays correct through stick (the surface
does not move), backward rotation (the blade meets its own cut) and bit-bounce (the
surface remembers the deepest pass, not the last one).

The interface is that of ``delay.py``: ``start``, ``depth``, ``same_piece``, ``commit``,
``EXACT_MOVE``.
"""

import math

import numpy as np

from .jit import leaf, part
from .layout import P_BLADES, P_NODE_SPACING, P_NODES_PER_RAD, P_OMEGA0, P_PHI0, P_V0

NAME = "surface"
# the depth of cut is linear in the bit angle between two nodes (``surface_at``), so a
# look-up moved along its derivative to another angle between the same nodes
# (``same_piece``) is the look-up at that angle, to rounding, however far it moves
EXACT_MOVE = True
NO_NODE = -(2**62)  # lower_node after backward motion: every node holds what the blade sees


@leaf
def init_surface(surface, node_spacing, nodes_per_rad, phi0, omega0, v0):
    """Fill the sector with the helix left by uniform drilling up to t = 0.

    Returns (lower_node, lower_old): the node the blade passed last and its value
    one pass earlier, which is what the blade sees between that node and the next.
    """
    m = surface.shape[0]
    sector = m * node_spacing
    k_end = math.floor(phi0 * nodes_per_rad)  # as surface_at finds it
    for k in range(k_end - m + 1, k_end + 1):
        surface[k % m] = v0 * (k * node_spacing - phi0) / omega0
    lower_old = v0 * (k_end * node_spacing - sector - phi0) / omega0
    return k_end, lower_old


@leaf
def wrap(k, m):
    """k modulo m for an integer-valued float k, as an integer index in [0, m).

    Exact for |k| < 2⁵⁰: floating-point division and rounding, corrected by one
    comparison, in place of a 64-bit integer division, which is slower by a multiple.
    A non-finite or larger k (a diverging candidate state, which the kernel then fails
    with a status) gives node 0, so that no index leaves the array.
    """
    if not abs(k) < 1.0e15:
        return 0
    index = int(k - m * np.floor(k * (1.0 / m)))
    if index >= m:
        index -= m
    elif index < 0:
        index += m
    return index


@leaf
def node_index(k, m, near_node, near_index):
    """``wrap(k, m)``, from a node ``near_node`` whose index ``near_index`` is known.

    The blade's nodes move by a few per step, so k lies within m of the node the blade
    passed last; the index is then that node's moved by their integer difference, one
    subtraction and one comparison on the step's chain of dependent operations instead of
    wrap's rounding. Exact, as wrap is; anywhere else (no node passed forward, a
    non-finite or far candidate) it is wrap's.
    """
    delta = k - near_node
    if near_node != NO_NODE and abs(delta) < m:
        index = near_index + int(delta)
        if index >= m:
            index -= m
        elif index < 0:
            index += m
        return index
    return wrap(k, m)


@part
def surface_at(angle, surface, nodes_per_rad, lower_node, lower_old, lower_index=-1):
    """Surface depth seen by the blade at ``angle`` (linear between nodes).

    ``nodes_per_rad`` is 1 / node spacing (a multiplication here, not a division);
    ``lower_index`` is the array index of ``lower_node`` (-1: not known).
    Returns (surface, its slope in the angle, the node k to the left as a float): the
    surface is exactly that line for angles whose node is k.
    """
    m = surface.shape[0]
    x = angle * nodes_per_rad
    k = np.floor(x)
    w = x - k
    idx = wrap(k, m) if lower_index < 0 else node_index(k, m, lower_node, lower_index)
    right_idx = idx + 1 if idx + 1 < m else 0
    left = lower_old if k == lower_node else surface[idx]
    right = surface[right_idx]
    return (1.0 - w) * left + w * right, (right - left) * nodes_per_rad, k


@part
def cut_surface(
    a_old, u_old, a_new, u_new, surface, node_spacing, nodes_per_rad, lower_node, lower_old,
    lower_index,
):  # fmt: skip
    """Lower the surface where the blade passed from (a_old, u_old) to (a_new, u_new).

    Node indices are found as in ``surface_at`` (angle × nodes_per_rad); ``lower_index``
    is the array index of ``lower_node``. Returns the updated (lower_node, lower_old,
    lower_index).
    """
    m = surface.shape[0]
    # the node of a_old: lower_node, unless the blade last moved back across a node (it
    # is the node of the angle committed last, the one this step starts from)
    k_old = lower_node if lower_node != NO_NODE else math.floor(a_old * nodes_per_rad)
    k_new = math.floor(a_new * nodes_per_rad)
    if k_new == k_old:
        return lower_node, lower_old, lower_index
    slope = (u_new - u_old) / (a_new - a_old)  # dU/dΦ along the step
    # nodes crossed: k_old+1 .. k_new forward, k_new+1 .. k_old backward; the node index
    # is wrapped once and then stepped, instead of one integer division per node
    first = k_old + 1 if k_new > k_old else k_new + 1
    last = k_new if k_new > k_old else k_old
    idx = node_index(float(first), m, lower_node, lower_index)
    for k in range(first, last + 1):
        if k == k_new and k_new > k_old:
            lower_old = surface[idx]
            lower_node = k
            lower_index = idx
        u = u_old + slope * (k * node_spacing - a_old)
        if u > surface[idx]:
            surface[idx] = u
        idx = idx + 1 if idx + 1 < m else 0
    if k_new < k_old:
        lower_node = NO_NODE
    return lower_node, lower_old, lower_index


@leaf
def start(par, surface):
    """The helix of uniform drilling; no lag to track."""
    lower_node, lower_old = init_surface(
        surface,
        par[P_NODE_SPACING],
        par[P_NODES_PER_RAD],
        par[P_PHI0],
        par[P_OMEGA0],
        par[P_V0],
    )
    # the formulation's index state (the delay's lag index) is lower_node's array index
    return wrap(float(lower_node), surface.shape[0]), lower_node, lower_old


@part
def depth(
    par, pos, vel, ang, spd, surface, i, t1, u1, v1, phi1, w1, h, j_start, lower_node, lower_old
):  # fmt: skip
    """Depth of cut at a candidate state, with ∂d/∂Φ and the node as the key (no lag)."""
    n = par[P_BLADES]
    s, slope, node = surface_at(phi1, surface, par[P_NODES_PER_RAD], lower_node, lower_old, j_start)
    return n * (u1 - s), j_start, 0.0, -n * slope, 0.0, node


@leaf
def same_piece(par, phi1, key):
    """Whether ``phi1`` lies between the same pair of nodes (the surface is a line there)."""
    return np.floor(phi1 * par[P_NODES_PER_RAD]) == key


@leaf
def commit(par, surface, p0, u0, p1, u1, j_new, lag, j_lag, lower_node, lower_old, max_lag):
    """After an accepted step: lower the surface where the blade passed; the index state
    ``j_lag`` follows ``lower_node``."""
    lower_node, lower_old, j_lag = cut_surface(
        p0,
        u0,
        p1,
        u1,
        surface,
        par[P_NODE_SPACING],
        par[P_NODES_PER_RAD],
        lower_node,
        lower_old,
        j_lag,
    )
    return j_lag, lower_node, lower_old, max_lag
