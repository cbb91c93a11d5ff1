"""Classical Runge-Kutta on (U, U̇, Φ, Φ̇): a second, independent method for verification.

The interface is that of ``linear_acceleration.py``; RK4 is explicit (``IMPLICIT``
false), so the kernel evaluates the accelerations at the end of every step, and it
carries no memory from step to step. The delayed look-up of each stage is taken on the
history and the stage's state; the law's factors are those of the step's start.
"""

import types

from numba import njit

from .contacts import make_forces
from .layout import P_DT
from .linear_acceleration import within
from .motion import accelerations
from .statistics import CONTRACT

NAME = "rk4"


@njit(inline="always", error_model="numpy")
def remember_nothing(cst, mem, d, branches):
    return mem


@njit(inline="always", error_model="numpy")
def no_accelerations(mem):
    return 0.0, 0.0


def make(law, depth):
    """The RK4 step for the law's and the formulation's kernel functions."""
    switching, factors = law.switching, law.factors
    forces = make_forces(law)
    depth_of = depth.depth

    @njit(error_model="numpy", _nrt=False, fastmath=CONTRACT)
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

    @njit(inline="always", error_model="numpy")
    def setup(par, lp):
        return (par[P_DT],)

    @njit(inline="always", error_model="numpy")
    def setup_step(par, lp, dt):
        return (dt,)

    @njit(inline="always", error_model="numpy")
    def start(cst, a_u, a_phi, d, f_t, f_w, branches):
        return (0,)

    @njit(inline="always", error_model="numpy")
    def remember(cst, mem, a_u, a_phi, d1, f_t, f_w, branches, changed):
        return mem

    @njit(inline="always", error_model="numpy")
    def step(
        par, lp, rows, phases, pos, vel, ang, spd, dep, surface, i, t1, j_lag, lower_node,
        lower_old, stick, rest, max_iterations, cst, mem, stride,
    ):  # fmt: skip
        """One RK4 step from step i (the end accelerations are left to the kernel); always
        of one stored step (no coarse steps: ``COARSE`` is false)."""
        dt = cst[0]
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
