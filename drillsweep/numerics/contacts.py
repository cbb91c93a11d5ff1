"""Torsional stick and axial rest: the set-valued contact laws, resolved at step ends.

Reading of the paper (docs/model.md, reading 4):

* Torsional stick is a mode, not a chattering sign function: when Φ̇ changes sign in
  contact and the driving torque K_t (Ω0 t − Φ) lies within the resisting torque
  [−T_f, T_c + T_f], the bit stops (Φ̇ = 0) and stays until the driving torque leaves
  that interval; otherwise it rotates backward, resisted by friction.
* Axial rest: when U̇ changes sign in contact the wear-flat force W_f H(U̇) takes the
  value α W_f, α in [0, 1], that holds the bit; the bit stays until the net force leaves
  that interval. While the bit is torsionally stuck it cannot penetrate (any downward
  force is carried by the rock); it may lift off.
* The friction torque of a bit that turns while at axial rest: eq. 8 multiplies T_f by
  the same H(U̇) as eq. 7 multiplies W_f, so read as one set-valued contact it is
  α T_f, the torque of the normal force the flats actually carry (``forces``; the
  default, ``solver.rest_torque=proportional``). ``solver.rest_torque=full`` applies
  the whole T_f, reading H(U̇) in eq. 8 as H(U̇ ≥ 0) (docs/model.md, reading 4).

A velocity that crosses zero inside a step is set to zero at the interpolated crossing
position, which is first order at the event and leaves the order of the integrator in
smooth phases intact. What the rock can resist comes from the law
(``holding_limits``), passed in as ``limits``.
"""

from .jit import NO, YES, part
from .layout import (
    BR_FRICTION_TORQUE,
    LIM_BACKWARD,
    LIM_CUT_WEIGHT,
    LIM_FLATS,
    LIM_FORWARD,
    P_CA,
    P_DT,
    P_KA,
    P_KT,
    P_OMEGA0,
    P_REST_PROPORTIONAL,
    P_V0,
    P_W0,
)

# solver.rest_torque: the value of par[P_REST_PROPORTIONAL] each reading sets
REST_TORQUES = {"proportional": 1.0, "full": 0.0}


def make_forces(bit_forces, holding_limits):
    """The law's bit-rock forces in the contact modes, with the rest-torque reading.

    ``forces(par, lp, t, u, d, f_t, f_w, branches, stick, rest)`` is the law's
    ``bit_forces`` except for a bit turning at axial rest, whose friction-torque factor
    ``branches[1]`` (sgn Φ̇ times H(U̇)) is scaled by the flats' share α when
    ``par[P_REST_PROPORTIONAL]`` is set.
    """

    @part
    def forces(par, lp, t, u, d, f_t, f_w, branches, stick, rest):
        if (
            rest
            and not stick
            and par[P_REST_PROPORTIONAL] != 0.0
            and branches[BR_FRICTION_TORQUE] != 0.0
        ):
            share = flats_share(par, holding_limits(lp, d, f_t, f_w), t, u, d)
            cut_t, friction_t, cut_w, friction_w = branches
            branches = (cut_t, friction_t * share, cut_w, friction_w)
        return bit_forces(lp, d, f_t, f_w, branches)

    return forces


@part
def in_contact(d, rest):
    """Whether the bit touches the rock: d > 0, or d = 0 at axial rest (H(0) = 1 then).

    A bit that rests axially while it turns meets, one blade sector on, the surface its
    own blades cut at the same height (at once if it turns backward): d = n (U − U) = 0
    exactly, and its wear flats still carry the load. Read as out of contact (H(0) = 0),
    that state chattered: the free bit moved down, came to rest at the crossing, which
    is its start, found d = 0 there and left rest again, every other step, so that the
    flats' reaction and friction torque acted in half the steps; in stick-band cells the
    chatter took up to a third of the window's steps (docs/model.md, reading 4). The
    laws' ``switching`` calls it too.
    """
    return d > 0.0 or (rest and d == 0.0)


@part
def _static_balance(par, t, u, phi, v, d, limits, stick, rest):
    """Driving torque, torque capacities and axial force on a bit at rest.

    Returns (driving torque, forward and backward torque capacity, axial force without
    the wear-flat term).
    """
    contact = in_contact(d, rest)
    drive = -par[P_KT] * (phi - par[P_OMEGA0] * t)
    cap_fwd = 0.0
    cap_bwd = 0.0
    if contact:
        cap_fwd = limits[LIM_FORWARD]
        cap_bwd = limits[LIM_BACKWARD]
    axial = par[P_W0] - par[P_CA] * v - par[P_KA] * (u - par[P_V0] * t)
    if contact and not stick:
        axial -= limits[LIM_CUT_WEIGHT]
    return drive, cap_fwd, cap_bwd, axial


@part
def _holds(axial, stick, limits):
    """Whether the rock holds a bit at axial rest: the axial force without the wear-flat
    term pushes down, by no more than W_f unless the bit is stuck (then the rock carries
    any downward force)."""
    return axial >= 0.0 and (stick or axial <= limits[LIM_FLATS])


@part
def _at_crossing(x0, rate0, rate1, dt):
    """Where x stands when its rate, linear over the step, crosses zero from ``rate0``
    to ``rate1`` (a rate that starts at zero crosses at the start)."""
    frac = rate0 / (rate0 - rate1) if rate0 != rate1 else 0.0
    return x0 + 0.5 * frac * dt * rate0


@part
def flats_share(par, limits, t, u, d):
    """α: the share of W_f that the wear flats carry to hold a bit at axial rest.

    The axial force on a bit at rest (``_static_balance`` at U̇ = 0: the cutting weight
    taken off) is α W_f; clipped to [0, 1], outside which the rest ends.
    """
    if limits[LIM_FLATS] <= 0.0:
        return 1.0
    _, _, _, held = _static_balance(par, t, u, 0.0, 0.0, d, limits, NO, YES)
    return min(max(held / limits[LIM_FLATS], 0.0), 1.0)


@part
def resolve(par, limits, t1, u0, v0, p0, w0, u1, v1, p1, w1, d1, stick, rest, stops):
    """Enter or leave stick and rest at the end of a step.

    ``limits`` = (forward torque capacity, backward, cutting weight, wear-flat weight
    limit) at the end state; ``stops`` says that neither branch of the wear flats gave
    the integrator's step a motion consistent with it, so that the bit stops at the
    step's crossing of U̇ = 0 (a step whose flats' branch contradicted its motion and
    was solved again consistently comes here as an ordinary step).
    Returns (u1, v1, p1, w1, stick, rest, changed).
    """
    dt = par[P_DT]
    changed = False

    # ---- torsional stick: enter at a sign change of Φ̇ in contact, leave on slip
    turns = w0 != w1 and (w0 > 0.0 >= w1 or w0 < 0.0 <= w1)
    if stick or (turns and in_contact(d1, rest)):
        drive, cap_fwd, cap_bwd, axial = _static_balance(
            par, t1, u1, p1, v1, d1, limits, stick, rest
        )
        if stick:
            if drive > cap_fwd or drive < -cap_bwd:
                stick = False
                changed = True
        elif -cap_bwd <= drive <= cap_fwd:
            p1 = _at_crossing(p0, w0, w1, dt)
            w1 = 0.0
            stick = True
            changed = True
    if stick and v1 > 0.0:  # no penetration without rotation
        v1 = 0.0
        rest = True
        changed = True

    # ---- axial rest on the wear flats (or on the rock while stuck); a bit that starts
    # a step at U̇ = 0 outside rest (it just left rest, or stopped) crosses U̇ = 0 too,
    # whichever way it ends moving: it rests again if the flats hold it at the step's
    # end (a chip's drop freed it only for part of the step), and goes on otherwise
    reverses = v0 != v1 and (v0 >= 0.0 >= v1 or v0 <= 0.0 <= v1)
    if stops and not rest and d1 > 0.0:
        u1 = _at_crossing(u0, v0, v1, dt)
        v1 = 0.0
        drive, cap_fwd, cap_bwd, axial = _static_balance(
            par, t1, u1, p1, 0.0, d1, limits, stick, NO
        )
        rest = _holds(axial, stick, limits)
        reverses = False  # the crossing is settled: the bit stopped at it
        changed = True
    if rest or (reverses and d1 > 0.0):
        drive, cap_fwd, cap_bwd, axial = _static_balance(
            par, t1, u1, p1, 0.0, d1, limits, stick, rest
        )
        if rest:
            if not in_contact(d1, rest) or not _holds(axial, stick, limits):
                rest = False
                changed = True
        else:
            holds = _holds(axial, stick, limits)
            # a reversal against the net force (downward beyond what the flats resist,
            # the bit turning upward; or upward, the bit turning down) is the step's
            # mean of its start and end accelerations carrying the sign of the start
            # across U̇ = 0: the bit stops at the crossing and goes on from rest with
            # the accelerations of its end state
            against = (v1 < 0.0 and not stick and axial > limits[LIM_FLATS]) or (
                v1 > 0.0 and axial < 0.0
            )
            if holds or against:
                u1 = _at_crossing(u0, v0, v1, dt)
                v1 = 0.0
                rest = holds
                changed = True
    return u1, v1, p1, w1, stick, rest, changed


@part
def far_from_switches(v, a_u, w, a_phi, d, d_margin, h):
    """Whether a state in contact, neither stuck nor at rest, stays clear of every switch
    of the contact laws for a time ``2h`` at its present accelerations: U̇ and Φ̇ keep
    their signs (the wear flats' H(U̇), stick and the sign of the friction torque) and d
    stays above ``d_margin`` (contact). Where this holds at both ends of a coarse step,
    and the step's velocities keep their signs in between (``keeps_sign``), no switch of
    the contact logic lies inside it."""
    return d > d_margin and v * (v + 2.0 * h * a_u) > 0.0 and w * (w + 2.0 * h * a_phi) > 0.0


@part
def keeps_sign(v0, a0, a1, h):
    """Whether ẋ = v₀ + τ a₀ + τ² (a₁ − a₀)/(2h), the velocity of a step whose
    acceleration is linear from a₀ to a₁, keeps the sign of v₀ for 0 ≤ τ ≤ h: it can
    change sign inside only at its extremum."""
    if a1 == a0:
        return True
    tau = -a0 * h / (a1 - a0)
    if tau <= 0.0 or tau >= h:
        return True
    return v0 * (v0 + 0.5 * tau * a0) > 0.0
