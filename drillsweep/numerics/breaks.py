"""Breaking points of the delay equation: where a higher-order coarse step must not go.

An event of the contact laws (a stick, a rest, a loss or regain of contact, a reversal of
U̇ or Φ̇) leaves a kink in the bit's history: a jump in an acceleration, or, where the
contact logic sets a velocity to zero, in a velocity. The depth of cut reads that
history one blade sector back in angle (d = n (U − U(t − t_n)), or the surface the
previous blade cut), so the forces meet the kink again once the bit has turned a
sector past the event's angle, as a kink of the same order, and smoother ones at the
sectors after (the breaking points of a delay equation: A. Bellen and M. Zennaro,
*Numerical Methods for Delay Differential Equations*, Oxford University Press, 2003).
A step of RK4 across one of them loses the method's order: the kernel's higher-order
coarse steps are not taken across the first ``EVENT_LEVELS`` images of any event, nor
across the first ``KICK_LEVELS`` of the kick at t = 0, the strongest kink (a jump in Φ̇);
steps of dt take them, as they take the events themselves.

The kernel records each event's angle range (the angles at the two stored steps around
it) in a ring of ``EVENT_SLOTS`` slots, a scratch array its caller allocates
(``record``), and asks before each coarse step whether the step's angles meet an image
(``meets_break``). Should the ring have overwritten an event whose images could still lie
ahead (the largest angle of the overwritten events is kept), the step is refused.
"""

from .jit import leaf, part

EVENT_SLOTS = 32  # events remembered
EVENT_LEVELS = 2  # images of an event (one per blade sector) that coarse steps avoid
KICK_LEVELS = 4  # images of the kick at t = 0 that they avoid
EVENT_FIELDS = 2  # each slot: the lower and upper angle of the event [rad]


@part
def record(events, count, lost_hi, angle_before, angle_after):
    """Record an event between two stored steps at these angles; (the new count, the
    largest upper angle of the events the ring has overwritten, ``lost_hi`` before)."""
    slot = EVENT_FIELDS * (count % EVENT_SLOTS)
    if count >= EVENT_SLOTS:
        lost_hi = max(lost_hi, events[slot + 1])
    events[slot] = min(angle_before, angle_after)
    events[slot + 1] = max(angle_before, angle_after)
    return count + 1, lost_hi


@leaf
def changes_sign_class(x_before, x_after):
    """Whether x moved between negative, zero and positive (a reversal, a stop or a start)."""
    return (x_before > 0.0) != (x_after > 0.0) or (x_before < 0.0) != (x_after < 0.0)


@part
def meets_break(events, count, lost_hi, angle_start, angle_end, kick_angle, sector, margin):
    """Whether a step turning from ``angle_start`` to ``angle_end`` (widened by ``margin``
    on each side) meets an image, one to a few blade sectors ``sector`` on, of the kick
    at ``kick_angle`` or of a recorded event (module docstring); ``lost_hi`` is the
    largest angle of an overwritten event (``record``)."""
    lo = min(angle_start, angle_end) - margin
    hi = max(angle_start, angle_end) + margin
    for k in range(1, KICK_LEVELS + 1):
        image = kick_angle + k * sector
        if lo <= image <= hi:
            return True
    kept = min(count, EVENT_SLOTS)
    # an overwritten event's images may lie up to EVENT_LEVELS sectors past its angle
    if lost_hi + EVENT_LEVELS * sector >= lo:
        return True
    for slot in range(kept):
        event_lo, event_hi = events[EVENT_FIELDS * slot], events[EVENT_FIELDS * slot + 1]
        for k in range(1, EVENT_LEVELS + 1):
            if event_hi + k * sector >= lo and event_lo + k * sector <= hi:
                return True
    return False
