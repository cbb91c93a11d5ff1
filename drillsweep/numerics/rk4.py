"""Classical Runge-Kutta on (U, U̇, Φ, Φ̇): a second, independent method for verification,
and the higher-order coarse step of smooth phases.

The interface is that of ``linear_acceleration.py``; RK4 is explicit (``IMPLICIT``
false), so the kernel evaluates the accelerations at the end of every step, and it
carries no memory from step to step. The delayed look-up of each stage is taken on the
history and the stage's state; the law's factors are those of the step's start.

``make_coarse`` gives the kernel's coarse step of ``solver.coarse_method = rk4``: one
RK4 step of m stored steps where the motion is smooth (in contact, neither stuck nor
at rest, clear of every switch, the law's factors steady at every stored step), whose
stored steps inside are filled by the quintic Hermite interpolant of the step's ends
(positions, velocities and accelerations) and whose depth of cut inside is the bit's
position minus the cubic Hermite interpolant, in time, of the surface the blade meets
(``fill``). Both are fourth-order accurate or better, so in the delay formulation the
history that later look-ups read keeps the order of the step (the bottom-hole surface
is linear between its nodes, whose spacing sets the surface formulation's error).
"""

import types

from .delay import hermite
from .jit import FIRST, NO, cold, leaf, part
from .layout import P_BLADES, P_DT
from .linear_acceleration import within
from .motion import accelerations, reactions

NAME = "rk4"


@leaf
def remember_nothing(cst, mem, d, branches):
    return mem


@leaf
def no_accelerations(mem):
    return 0.0, 0.0


def make(law, depth):
    """The RK4 step for the law's and the formulation's kernel functions."""
    switching, factors = law.switching, law.factors
    forces = law.forces
    depth_of = depth.depth

    @cold
    def stage(par, lp, rows, phases, pos, vel, ang, spd, surface, args, t, u, v, phi, w, h):
        """Derivatives (U̇, Ü, Φ̇, Φ̈) at one stage, a time ``h`` after step i."""
        i, phi_start, d_start, j_lag, lower_node, lower_old, stick, rest = args
        if h == 0.0:
            d = d_start
        else:
            d, _, _, _, _, _ = depth_of(
                par, pos, vel, ang, spd, surface, i, t, u, v, phi, w, h, j_lag, lower_node,
                lower_old,
            )  # fmt: skip
        f_t, f_w = factors(lp, rows, phases, phi - phi_start, d_start)
        branches = switching(d, v, w, stick, rest)
        weight, torque = forces(par, lp, t, u, d, f_t, f_w, branches, stick, rest)
        a_u, a_phi = accelerations(par, t, u, v, phi, w, weight, torque, stick, rest)
        return (0.0 if rest else v), a_u, (0.0 if stick else w), a_phi

    @leaf
    def setup(par, lp):
        return (par[P_DT],)

    @leaf
    def setup_step(par, lp, dt):
        return (dt,)

    @leaf
    def start(cst, a_u, a_phi, d, f_t, f_w, branches):
        return (FIRST,)

    @leaf
    def remember(cst, mem, a_u, a_phi, d1, f_t, f_w, branches, changed):
        return mem

    @part
    def step(
        par, lp, rows, phases, pos, vel, ang, spd, dep, surface, i, t1, j_lag, lower_node,
        lower_old, stick, rest, max_iterations, cst, mem, stride,
    ):  # fmt: skip
        """One RK4 step from step i (the end accelerations are left to the kernel); always
        of one stored step (no coarse steps: ``COARSE`` is false)."""
        (dt,) = cst
        u0_, v0_, p0_, w0_ = pos[i], vel[i], ang[i], spd[i]
        t0 = i * dt
        h = 0.5 * dt
        args = (i, p0_, dep[i], j_lag, lower_node, lower_old, stick, rest)
        ctx = (par, lp, rows, phases, pos, vel, ang, spd, surface)
        k1 = stage(*ctx, args, t0, u0_, v0_, p0_, w0_, 0.0)
        k2 = stage(
            *ctx, args, t0 + h, u0_ + h * k1[0], v0_ + h * k1[1], p0_ + h * k1[2],
            w0_ + h * k1[3], h,
        )  # fmt: skip
        k3 = stage(
            *ctx, args, t0 + h, u0_ + h * k2[0], v0_ + h * k2[1], p0_ + h * k2[2],
            w0_ + h * k2[3], h,
        )  # fmt: skip
        k4 = stage(
            *ctx, args, t1, u0_ + dt * k3[0], v0_ + dt * k3[1], p0_ + dt * k3[2],
            w0_ + dt * k3[3], dt,
        )  # fmt: skip
        sixth = dt / 6.0
        u1 = u0_ + sixth * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0])
        v1 = v0_ + sixth * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1])
        p1 = p0_ + sixth * (k1[2] + 2.0 * k2[2] + 2.0 * k3[2] + k4[2])
        w1 = w0_ + sixth * (k1[3] + 2.0 * k2[3] + 2.0 * k3[3] + k4[3])
        if stick:
            p1, w1 = p0_, 0.0
        if rest:
            u1, v1 = u0_, 0.0
        d1, j_new, lag, _, _, _ = depth_of(
            par, pos, vel, ang, spd, surface, i, t1, u1, v1, p1, w1, dt, j_lag, lower_node,
            lower_old,
        )  # fmt: skip
        f_t, f_w = factors(lp, rows, phases, p1 - p0_, dep[i])
        return u1, v1, p1, w1, d1, j_new, lag, f_t, f_w, 0.0, 0.0, (0.0, 0.0, 0.0, 0.0), 4, False

    return types.SimpleNamespace(
        NAME=NAME,
        IMPLICIT=False,
        COARSE=False,
        setup=setup,
        setup_step=setup_step,
        within=within,  # these three are not used: no coarse steps
        restart=remember_nothing,
        present_accelerations=no_accelerations,
        start=start,
        step=step,
        remember=remember,
    )


@leaf
def quintic_coefficients(x0, v0, a0, x1, v1, a1, h):
    """The quintic Hermite interpolant of a step's ends (x, ẋ, ẍ at both; exact for
    polynomials of degree 5) as x(s) = x₀ + s h v₀ + s² h² a₀/2 + c₃ s³ + c₄ s⁴ + c₅ s⁵
    in the fraction s of the step of length h: (x₀, h v₀, h² a₀, c₃, c₄, c₅, 1/h).

    The start's cubic is kept apart from the correction that closes the end's mismatch,
    so that the correction keeps its digits when the step is smooth.
    """
    hv0, h2a0 = h * v0, h * h * a0
    # the end's mismatch of the start's cubic, in x, h ẋ and h² ẍ
    e0 = x1 - (x0 + hv0 + 0.5 * h2a0)
    e1 = h * v1 - (hv0 + h2a0)
    e2 = h * h * a1 - h2a0
    c3 = 10.0 * e0 - 4.0 * e1 + 0.5 * e2
    c4 = -15.0 * e0 + 7.0 * e1 - e2
    c5 = 6.0 * e0 - 3.0 * e1 + 0.5 * e2
    return x0, hv0, h2a0, c3, c4, c5, 1.0 / h


@leaf
def quintic(coefficients, s):
    """(x, ẋ, ẍ) of ``quintic_coefficients`` at the fraction ``s`` of the step."""
    x0, hv0, h2a0, c3, c4, c5, inv_h = coefficients
    s2 = s * s
    x = x0 + s * hv0 + 0.5 * s2 * h2a0 + s2 * s * (c3 + s * (c4 + s * c5))
    v = (hv0 + s * h2a0 + s2 * (3.0 * c3 + s * (4.0 * c4 + s * 5.0 * c5))) * inv_h
    a = (h2a0 + s * (6.0 * c3 + s * (12.0 * c4 + s * 20.0 * c5))) * (inv_h * inv_h)
    return x, v, a


def _make_smooth_stage(law, depth):
    """``stage``: (Ü, Φ̈) at a coarse step's stage, and ``smooth_accelerations``."""
    switching, forces, depth_of = law.switching, law.forces, depth.depth

    @part
    def smooth_accelerations(par, lp, t, u, v, phi, w, d, f_t, f_w):
        """(Ü, Φ̈) of a bit in contact, neither stuck nor at rest, and its branches."""
        branches = switching(d, v, w, NO, NO)
        weight, torque = forces(par, lp, t, u, d, f_t, f_w, branches, NO, NO)
        a_u, a_phi = accelerations(par, t, u, v, phi, w, weight, torque, NO, NO)
        return a_u, a_phi, branches

    @part
    def stage(par, lp, pos, vel, ang, spd, surface, i, t, u, v, phi, w, tau, j_lag, lower_node, lower_old, f_t, f_w):  # fmt: skip  # noqa: E501
        """(Ü, Φ̈) at a stage state a time ``tau`` after step i."""
        d, _, _, _, _, _ = depth_of(
            par, pos, vel, ang, spd, surface, i, t, u, v, phi, w, tau, j_lag, lower_node,
            lower_old,
        )  # fmt: skip
        a_u, a_phi, _ = smooth_accelerations(par, lp, t, u, v, phi, w, d, f_t, f_w)
        return a_u, a_phi

    return stage, smooth_accelerations


def make_coarse(law, depth):
    """The coarse RK4 step and its fill for the law's and the formulation's kernel
    functions (module docstring)."""
    depth_of = depth.depth
    factors_are_steady = law.factors_are_steady
    stage, smooth_accelerations = _make_smooth_stage(law, depth)

    @part
    def coarse_step(par, lp, pos, vel, ang, spd, surface, i, h, d0, a_u0, a_phi0, j_lag, lower_node, lower_old, f_t, f_w):  # fmt: skip  # noqa: E501
        """One RK4 step of length h from step i, whose depth of cut and accelerations are
        d0 and (a_u0, a_phi0), with constant factors (f_t, f_w).

        Returns the end's (U, U̇, Φ, Φ̇, d, lag index, t_n, Ü, Φ̈, branches), the surface
        the blade meets, n U − d, and its rate at both ends (s0, ṡ0, s1, ṡ1), and
        whether those rates are known (the look-ups at both ends on a stretch of the
        history where the bit turned forward)."""
        dt = par[P_DT]
        n = par[P_BLADES]
        u0, v0, p0, w0 = pos[i], vel[i], ang[i], spd[i]
        t0 = i * dt
        half = 0.5 * h
        # the start's look-up again, for the rate of the surface the blade meets there
        # (its depth of cut is the stored one)
        _, _, _, dd0, _, key0 = depth_of(
            par, pos, vel, ang, spd, surface, i, t0, u0, v0, p0, w0, 0.0, j_lag, lower_node,
            lower_old,
        )  # fmt: skip
        # k1 = (v0, a0); k2, k3 at the middle, k4 at the end
        u2, v2, p2, w2 = u0 + half * v0, v0 + half * a_u0, p0 + half * w0, w0 + half * a_phi0
        au2, ap2 = stage(par, lp, pos, vel, ang, spd, surface, i, t0 + half, u2, v2, p2, w2, half, j_lag, lower_node, lower_old, f_t, f_w)  # fmt: skip  # noqa: E501
        u3, v3, p3, w3 = u0 + half * v2, v0 + half * au2, p0 + half * w2, w0 + half * ap2
        au3, ap3 = stage(par, lp, pos, vel, ang, spd, surface, i, t0 + half, u3, v3, p3, w3, half, j_lag, lower_node, lower_old, f_t, f_w)  # fmt: skip  # noqa: E501
        u4, v4, p4, w4 = u0 + h * v3, v0 + h * au3, p0 + h * w3, w0 + h * ap3
        au4, ap4 = stage(par, lp, pos, vel, ang, spd, surface, i, t0 + h, u4, v4, p4, w4, h, j_lag, lower_node, lower_old, f_t, f_w)  # fmt: skip  # noqa: E501
        sixth = h / 6.0
        u1 = u0 + sixth * (v0 + 2.0 * v2 + 2.0 * v3 + v4)
        v1 = v0 + sixth * (a_u0 + 2.0 * au2 + 2.0 * au3 + au4)
        p1 = p0 + sixth * (w0 + 2.0 * w2 + 2.0 * w3 + w4)
        w1 = w0 + sixth * (a_phi0 + 2.0 * ap2 + 2.0 * ap3 + ap4)
        t1 = t0 + h
        d1, j_new, lag, dd1, _, key1 = depth_of(
            par, pos, vel, ang, spd, surface, i, t1, u1, v1, p1, w1, h, j_lag, lower_node,
            lower_old,
        )  # fmt: skip
        au1, ap1, branches = smooth_accelerations(par, lp, t1, u1, v1, p1, w1, d1, f_t, f_w)
        # the surface the blade meets is s = n U − d; at a fixed bit position d moves
        # with the angle by ∂d/∂Φ, so ṡ = −(∂d/∂Φ) Φ̇. The delay's look-up gives no
        # derivative (key NaN) where the bit stopped or turned back in the interval
        rates_known = key0 == key0 and key1 == key1
        return (
            u1, v1, p1, w1, d1, j_new, lag, au1, ap1, branches,
            n * u0 - d0, -dd0 * w0, n * u1 - d1, -dd1 * w1, rates_known,
        )  # fmt: skip

    @part
    def fill(par, lp, rows, pos, vel, ang, spd, dep, wob, tob, i, stride, h, a_u0, a_phi0, u1, v1, p1, w1, a_u1, a_phi1, s0, r0, s1, r1, d_margin):  # fmt: skip  # noqa: E501
        """Write the stored steps i+1 .. i+stride−1 inside a coarse step from its ends
        (module docstring); False, and the step is to be discarded, as soon as one of
        them leaves the smooth phase: its depth of cut at or below ``d_margin``, a
        velocity that changed sign, or the law's factors no longer steady there."""
        dt = par[P_DT]
        n = par[P_BLADES]
        u0, v0, p0, w0 = pos[i], vel[i], ang[i], spd[i]
        inv_stride = 1.0 / stride
        axial = quintic_coefficients(u0, v0, a_u0, u1, v1, a_u1, h)
        torsional = quintic_coefficients(p0, w0, a_phi0, p1, w1, a_phi1, h)
        for k in range(1, stride):
            s = k * inv_stride
            uk, vk, auk = quintic(axial, s)
            pk, wk, apk = quintic(torsional, s)
            dk = n * uk - hermite(s0, r0, s1, r1, h, s)
            if not (
                dk > d_margin
                and vk * v0 > 0.0
                and wk * w0 > 0.0
                and factors_are_steady(lp, rows, wk * dt, dk)
            ):
                return False
            ik = i + k
            pos[ik], vel[ik], ang[ik], spd[ik], dep[ik] = uk, vk, pk, wk, dk
            wob[ik], tob[ik] = reactions(par, ik * dt, uk, vk, pk, wk, auk, apk)
        return True

    return types.SimpleNamespace(coarse_step=coarse_step, fill=fill)
