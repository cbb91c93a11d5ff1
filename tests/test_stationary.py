"""The ω0–ν plane (Table 2) and the stationary solution (eqs. 5-10)."""

import math

import numpy as np
import pytest

from drillsweep import (
    DrillString,
    ParameterError,
    feed_from_weight_on_bit,
    stationary_drilling,
    to_dimensional,
    to_dimensionless,
)

# Table 2 of the paper: (ν, ω0) of reference [15] and (V0 [m/s], Ω0 [rad/s]); and the
# experiment point of section 5.
TABLE2 = [
    (0.6416, 7.336, 0.00063, 20.95),
    (1.401, 9.17, 0.00137, 26.18),
    (1.099, 2.934, 0.001075, 8.377),
    (1.0, 6.0, 0.00098, 17.13),
]


@pytest.mark.parametrize(("nu", "omega0", "feed", "speed"), TABLE2)
def test_table2_converts_within_half_a_percent(nu, omega0, feed, speed):
    rotation_speed, feed_velocity = to_dimensional(omega0, nu)
    assert rotation_speed == pytest.approx(speed, rel=5e-3)
    assert feed_velocity == pytest.approx(feed, rel=5e-3)
    back = to_dimensionless(rotation_speed, feed_velocity)
    assert back == pytest.approx((omega0, nu), rel=1e-13)


def test_conversion_broadcasts_over_arrays():
    speed, feed = to_dimensional(np.array([1.0, 2.0]), np.array([[0.5], [1.0]]))
    assert speed.shape == (2,) and feed.shape == (2, 1)


@pytest.mark.parametrize(
    ("omega0", "nu", "field"), [(0.0, 1.0, "omega0"), (-2.0, 1.0, "omega0"), (3.0, -0.1, "nu")]
)
def test_plane_rejects_points_outside_the_operating_window(omega0, nu, field):
    with pytest.raises(ParameterError, match=field) as info:
        stationary_drilling(omega0, nu)
    assert "allowed" in str(info.value)


def _eq7_eq8_residuals(ds: DrillString, omega0: float, nu: float, t: float):
    """Residuals of eqs. 7-8, with the delay from eq. 5, on the stationary solution.

    Written out from the paper's equations directly, independent of ``stationary.py``
    and the law's module except for the solution they computed (its W0 and twist).
    """
    s = stationary_drilling(omega0, nu, ds)
    n = ds.n_blades

    def displacement(time):
        return s.feed_velocity * time

    def angle(time):
        return s.twist_offset + s.rotation_speed * time

    # eq. 5 for t_n, by bisection on Φ(t) - Φ(t - t_n) = 2π/n
    lo, hi = 0.0, 10.0 * s.delay
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if angle(t) - angle(t - mid) < 2 * math.pi / n:
            lo = mid
        else:
            hi = mid
    t_n = 0.5 * (lo + hi)
    d = n * (displacement(t) - displacement(t - t_n))  # eq. 6
    w_c = ds.cutting_inclination * ds.rock_specific_energy * ds.bit_radius * d  # eq. 2
    t_c = ds.bit_radius**2 * ds.rock_specific_energy * d / 2
    w_f = ds.contact_pressure * ds.bit_radius * ds.wear_flat_length  # eq. 3
    t_f = ds.friction_coefficient * ds.wear_flat_orientation * ds.bit_radius * w_f / 2
    # eq. 7 with the weight on bit W0 the code computed (eq. 9), the forces from eqs. 2-3
    w0 = s.weight_on_bit
    axial = (
        ds.axial_damping * s.feed_velocity
        + ds.axial_stiffness * (displacement(t) - s.feed_velocity * t)
        - (w0 - w_c - w_f)
    )
    torsional = (
        ds.torsional_damping * s.rotation_speed
        + ds.torsional_stiffness * (angle(t) - s.rotation_speed * t)
        + t_c
        + t_f
    )
    return axial / w0, torsional / s.torque_on_bit, t_n, s


@pytest.mark.parametrize(("nu", "omega0", "feed", "speed"), TABLE2)
def test_stationary_solution_satisfies_eqs_5_to_9_to_round_off(nu, omega0, feed, speed):
    ds = DrillString()
    for t in (0.0, 1.7, 250.0):
        axial, torsional, t_n, s = _eq7_eq8_residuals(ds, omega0, nu, t)
        assert abs(axial) < 1e-12
        assert abs(torsional) < 1e-12
        assert t_n == pytest.approx(2 * math.pi / (ds.n_blades * s.rotation_speed), rel=1e-12)
    assert s.depth_of_cut == pytest.approx(2 * math.pi * s.feed_velocity / s.rotation_speed)
    assert s.weight_on_bit == pytest.approx(
        ds.axial_damping * s.feed_velocity + s.cutting_weight + s.friction_weight
    )


@pytest.mark.parametrize(("nu", "omega0", "feed", "speed"), TABLE2)
def test_eq10_inverts_eq9(nu, omega0, feed, speed):
    s = stationary_drilling(omega0, nu)
    recovered = feed_from_weight_on_bit(s.weight_on_bit, s.rotation_speed)
    assert recovered == pytest.approx(s.feed_velocity, rel=1e-13)


def test_eq10_rejects_a_weight_below_friction():
    with pytest.raises(ParameterError, match="weight_on_bit"):
        feed_from_weight_on_bit(100.0, 10.0)
