"""Linear stability of stationary drilling (reference [15]); the law supplies its coupling.

Linearisation
-------------
Write U = V0 t + u, Φ = Φ0 + Ω0 t + φ and t_n = t_n0 + τ about stationary drilling
(``stationary.py``). Eq. 5 to first order gives Ω0 τ = -(φ(t) - φ(t - t_n0)), so the
depth of cut (eq. 6) varies as

    δd = n [ u(t) - u(t - T) - (V0/Ω0) (φ(t) - φ(t - T)) ],        T = t_n0 = 2π/(nΩ0).

All Heaviside factors of eqs. 7-8 equal one near stationary drilling and the friction
terms are constant, so with q = (u, φ)

    diag(M, I) q'' + diag(C_a, C_t) q' + diag(K_a, K_t) q + G (q(t) - q(t - T)) = 0,
    G = n [[ξ ε a, -ξ ε a V0/Ω0], [ε a²/2, -(ε a²/2) V0/Ω0]],

a linear retarded delay equation with characteristic matrix
Δ(λ) = λ² M + λ C + K + (1 - e^{-λT}) G.

Spectral method
---------------
Its rightmost roots are computed by Chebyshev collocation of the solution operator's
generator (Breda, Maset & Vermiglio, SIAM J. Sci. Comput. 27:482, 2005). Only the
positions q enter with delay, so the discrete state is q at the N+1 Chebyshev points
of [-T, 0] together with the velocity q'(0): a (2N + 4)-square matrix whose
eigenvalues converge spectrally to the roots of det Δ(λ) = 0 as N grows. The rightmost
candidates are then polished by Newton's method on det Δ(λ), which makes them exact
to round-off; N is chosen per point from the delay so that the spectral stage resolves
every root that can reach the right half plane.
"""

import math
import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
import xarray as xr

from .laws import OriginalLaw
from .parameters import DrillString
from .plane import check_plane_point, to_dimensional
from .validation import ParameterError, check_integer

MAX_NODES = 96  # upper bound of the collocation nodes chosen per point


@dataclass(frozen=True)
class LinearisedDrilling:
    """Matrices of the linearised equations at one or several operating points.

    Shapes: ``mass``, ``damping``, ``stiffness`` are (2,) diagonals; ``coupling`` is
    (P, 2, 2) and ``delay`` is (P,) for P points.
    """

    mass: np.ndarray
    damping: np.ndarray
    stiffness: np.ndarray
    coupling: np.ndarray
    delay: np.ndarray


def linearise(
    omega0, nu, drillstring: DrillString | None = None, *, bit_rock_coupling=True, law=None
):
    """Linearised equations about stationary drilling at the points (ω0, ν) (flattened).

    ``law`` (default: the original law) supplies the coupling G of its cutting forces
    (``BitRockLaw.coupling``); a law without a linearisation is an error.
    ``bit_rock_coupling=False`` drops G: two independent damped oscillators remain, whose
    roots are known in closed form (used as a check of the spectral method).
    """
    ds = drillstring or DrillString()
    law = law or OriginalLaw()
    omega0, nu = np.broadcast_arrays(*check_plane_point(omega0, nu))
    rotation_speed, feed_velocity = to_dimensional(omega0.ravel(), nu.ravel(), ds)
    ratio = np.atleast_1d(feed_velocity / rotation_speed)  # V0/Ω0 [m/rad]
    coupling = np.zeros((ratio.size, 2, 2))
    if bit_rock_coupling:
        coupling = law.coupling(ds, ratio)
        if coupling is None:
            raise ParameterError("model", law.name, "a law with a linearisation (original)")
    return LinearisedDrilling(
        mass=np.array([ds.mass, ds.inertia]),
        damping=np.array([ds.axial_damping, ds.torsional_damping]),
        stiffness=np.array([ds.axial_stiffness, ds.torsional_stiffness]),
        coupling=coupling,
        delay=2.0 * math.pi / (ds.n_blades * np.atleast_1d(rotation_speed)),
    )


def chebyshev_differentiation(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Chebyshev points x_j = cos(jπ/n), j = 0..n, and the differentiation matrix on them.

    Standard construction (Trefethen, *Spectral Methods in MATLAB*, SIAM 2000, ch. 6),
    with the diagonal set by the negative row sums for accuracy.
    """
    x = np.cos(np.pi * np.arange(n + 1) / n)
    c = np.ones(n + 1)
    c[0] = c[-1] = 2.0
    c *= (-1.0) ** np.arange(n + 1)
    dx = x[:, None] - x[None, :]
    d = np.outer(c, 1.0 / c) / (dx + np.eye(n + 1))
    d -= np.diag(d.sum(axis=1))
    return x, d


def generator_matrices(lin: LinearisedDrilling, n_nodes: int) -> np.ndarray:
    """Collocated generators, shape (P, 2N+4, 2N+4), for ``n_nodes`` = N.

    State ordering: q(θ_0 = 0), q(θ_1), ..., q(θ_N = -T), then q'(0); each q is (u, φ).
    """
    n = n_nodes
    _, d = chebyshev_differentiation(n)
    points = lin.delay.size
    size = 2 * (n + 1) + 2
    a = np.zeros((points, size, size))
    scale = 2.0 / lin.delay  # dθ/dx on θ = T (x - 1) / 2
    # rows of q(θ_j), j >= 1: the derivative of the collocation polynomial
    for comp in range(2):
        rows = 2 * np.arange(1, n + 1) + comp
        cols = 2 * np.arange(n + 1) + comp
        a[:, rows[:, None], cols[None, :]] = scale[:, None, None] * d[1:, :][None, :, :]
    # rows of q(0): its derivative is the velocity state
    vel = 2 * (n + 1)
    a[:, 0, vel] = 1.0
    a[:, 1, vel + 1] = 1.0
    # rows of q'(0): the equations of motion
    inv_mass = 1.0 / lin.mass
    for comp in range(2):
        row = vel + comp
        a[:, row, vel + comp] = -lin.damping[comp] * inv_mass[comp]
        a[:, row, comp] = -lin.stiffness[comp] * inv_mass[comp]
        for other in range(2):
            g = lin.coupling[:, comp, other] * inv_mass[comp]
            a[:, row, other] -= g  # G q(t)
            a[:, row, 2 * n + other] += g  # -G q(t - T)
    return a


def characteristic_function(lin: LinearisedDrilling, lam: np.ndarray):
    """det Δ(λ) and its derivative for roots ``lam`` of shape (P, k)."""
    m, c, k = lin.mass, lin.damping, lin.stiffness
    t = lin.delay[:, None]
    g = lin.coupling[:, None, :, :]
    decay = np.exp(-lam * t)
    e, de = 1.0 - decay, t * decay
    poly = lam[..., None] ** 2 * m + lam[..., None] * c + k  # (P, k, 2) diagonal
    dpoly = 2.0 * lam[..., None] * m + c
    d11 = poly[..., 0] + e * g[..., 0, 0]
    d22 = poly[..., 1] + e * g[..., 1, 1]
    d12, d21 = e * g[..., 0, 1], e * g[..., 1, 0]
    f = d11 * d22 - d12 * d21
    df = (
        (dpoly[..., 0] + de * g[..., 0, 0]) * d22
        + d11 * (dpoly[..., 1] + de * g[..., 1, 1])
        - de * g[..., 0, 1] * d21
        - d12 * de * g[..., 1, 0]
    )
    return f, df


def polish_roots(lin: LinearisedDrilling, guesses: np.ndarray, iterations: int = 30):
    """Newton's method on det Δ(λ) from ``guesses`` (P, k); returns roots and a converged mask."""
    lam = guesses.astype(complex).copy()
    converged = np.zeros(lam.shape, dtype=bool)
    for _ in range(iterations):
        f, df = characteristic_function(lin, lam)
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(df != 0.0, f / df, 0.0)
        step = np.where(converged, 0.0, step)
        lam = lam - step
        converged |= np.abs(step) <= 1e-13 * np.maximum(np.abs(lam), 1.0)
        if converged.all():
            break
    drift = np.abs(lam - guesses) <= 0.05 * np.maximum(np.abs(guesses), 1.0)
    return lam, converged & drift & np.isfinite(lam)


def default_nodes(lin: LinearisedDrilling, resolution: float = 1.0) -> np.ndarray:
    """Collocation nodes N per point: enough to resolve every root that can be unstable.

    Roots with |λ| above λ_max = 2 √((K_a + n ξ ε a)/M) lie far in the left half plane
    (for |λ| → ∞ the delayed term is dominated by inertia), so the spectral stage must
    resolve e^{λθ} on [-T, 0] for |λ| <= λ_max, which takes N ≈ 10 + 0.6 λ_max T.
    """
    axial_cutting = lin.stiffness[0] + np.abs(lin.coupling[:, 0, 0])
    scale = 2.0 * np.sqrt(np.maximum(axial_cutting / lin.mass[0], lin.stiffness[1] / lin.mass[1]))
    nodes = np.ceil(resolution * (10.0 + 0.6 * scale * lin.delay)).astype(int)
    # a cap keeps extreme parameters (very stiff strings, very long delays) affordable;
    # the rightmost roots are then still polished by Newton from the coarser estimates
    return np.minimum(nodes, MAX_NODES)


def rightmost_roots(lin: LinearisedDrilling, n_nodes, *, polish=True, candidates=4, threads=None):
    """Rightmost characteristic root of each point (Im >= 0), shape (P,), complex [1/s].

    Points are solved in chunks of equal N; LAPACK releases the GIL, so chunks run on
    ``threads`` threads (default: one per core).
    """
    n_nodes = np.broadcast_to(np.asarray(n_nodes, dtype=int), lin.delay.shape)
    tasks = []
    for n in np.unique(n_nodes):
        idx = np.flatnonzero(n_nodes == n)
        tasks += [(int(n), chunk) for chunk in np.array_split(idx, max(1, idx.size // 256))]

    def solve(task):
        n, chunk = task
        sub = _subset(lin, chunk)
        eig = np.linalg.eigvals(generator_matrices(sub, n))
        eig = np.where(eig.imag >= -1e-9 * np.abs(eig), eig, -np.inf)  # upper half plane
        order = np.argsort(-eig.real, axis=1)[:, :candidates]
        guesses = np.take_along_axis(eig, order, axis=1)
        roots = guesses
        if polish:
            polished, ok = polish_roots(sub, guesses)
            roots = np.where(ok, polished, guesses)
        chosen = roots[np.arange(roots.shape[0]), np.argmax(roots.real, axis=1)]
        return chunk, chosen.real + 1j * np.abs(chosen.imag)

    out = np.empty(lin.delay.size, dtype=complex)
    with ThreadPoolExecutor(max_workers=threads or os.cpu_count()) as pool:
        for chunk, roots in pool.map(solve, tasks):
            out[chunk] = roots
    return out


def _subset(lin: LinearisedDrilling, idx: np.ndarray) -> LinearisedDrilling:
    return LinearisedDrilling(
        lin.mass, lin.damping, lin.stiffness, lin.coupling[idx], lin.delay[idx]
    )


def rightmost_root(
    omega0: float,
    nu: float,
    drillstring: DrillString | None = None,
    *,
    n_nodes: int | None = None,
    polish: bool = True,
    law=None,
) -> complex:
    """Rightmost characteristic root of stationary drilling at (ω0, ν), original model.

    Returns a complex number in 1/s: the real part is the growth rate of the dominant
    mode (negative: stable), the imaginary part its angular frequency (>= 0) in rad/s.
    """
    lin = linearise(float(omega0), float(nu), drillstring, law=law)
    nodes = default_nodes(lin) if n_nodes is None else check_integer("n_nodes", n_nodes, lower=2)
    return complex(rightmost_roots(lin, nodes, polish=polish)[0])


def growth_rates(omega0, nu, drillstring: DrillString | None = None, *, law=None):
    """Growth rate [1/s] of the rightmost root at each point (ω0, ν) of flat arrays."""
    omega0, nu = check_plane_point(np.atleast_1d(omega0), np.atleast_1d(nu))
    lin = linearise(omega0, nu, drillstring or DrillString(), law=law or OriginalLaw())
    return rightmost_roots(lin, default_nodes(lin)).real


def linear_stability_map(
    omega0_values,
    nu_values,
    drillstring: DrillString | None = None,
    *,
    resolution: float = 1.0,
    law=None,
) -> xr.Dataset:
    """Growth rate, frequency and stability of stationary drilling over a grid of the plane.

    Returns a Dataset over dims ``(nu, omega0)`` with ``growth_rate`` [1/s],
    ``frequency`` [rad/s] and boolean ``stable`` (growth rate < 0).
    """
    omega0_values, nu_values = check_plane_point(
        np.atleast_1d(omega0_values), np.atleast_1d(nu_values)
    )
    ds = drillstring or DrillString()
    nu_grid, omega_grid = np.meshgrid(nu_values, omega0_values, indexing="ij")
    law = law or OriginalLaw()
    lin = linearise(omega_grid, nu_grid, ds, law=law)
    roots = rightmost_roots(lin, default_nodes(lin, resolution)).reshape(nu_grid.shape)
    rotation_speed, feed_velocity = to_dimensional(omega0_values, nu_values, ds)
    return xr.Dataset(
        {
            "growth_rate": (
                ("nu", "omega0"),
                roots.real,
                {"units": "1/s", "long_name": "growth rate of the rightmost root"},
            ),
            "frequency": (
                ("nu", "omega0"),
                roots.imag,
                {"units": "rad/s", "long_name": "angular frequency of the rightmost root"},
            ),
            "stable": (
                ("nu", "omega0"),
                roots.real < 0.0,
                {"long_name": "stationary drilling is linearly stable"},
            ),
        },
        coords={
            "omega0": ("omega0", omega0_values, {"units": "1", "long_name": "ω0 = Ω0/ω_t"}),
            "nu": ("nu", nu_values, {"units": "1", "long_name": "ν = V0/v_ref"}),
            "rotation_speed": (
                "omega0",
                rotation_speed,
                {"units": "rad/s", "long_name": "top-drive rotation speed Ω0"},
            ),
            "feed_velocity": (
                "nu",
                feed_velocity,
                {"units": "m/s", "long_name": "top-drive feed velocity V0"},
            ),
        },
        attrs={
            "title": f"Linear stability of stationary drilling ({law.name} model)",
            "model": law.name,
            "method": "Chebyshev collocation of the DDE generator, Newton-polished",
            "reference_velocity": ds.reference_velocity,
        },
    )


def stability_boundary(
    stability_map: xr.Dataset, variable: str = "growth_rate", level=0.0, dims=("nu", "omega0")
):
    """The curves where ``variable`` crosses ``level``: a list of (k, 2) arrays of
    (column, row) coordinates of the 2-D plane ``dims`` = (rows, columns), (ω0, ν) by
    default."""
    import contourpy

    rows, columns = dims
    field = stability_map[variable].transpose(rows, columns).values.astype(float)
    generator = contourpy.contour_generator(
        stability_map[columns].values, stability_map[rows].values, field
    )
    return [np.asarray(line) for line in generator.lines(level)]


def ascii_map(stability_map: xr.Dataset, width: int = 72, height: int = 24) -> str:
    """A character picture of the stable region ('#': stable), ν upwards, ω0 rightwards."""
    sub = stability_map["stable"].isel(
        omega0=np.linspace(0, stability_map.sizes["omega0"] - 1, width).round().astype(int),
        nu=np.linspace(0, stability_map.sizes["nu"] - 1, height).round().astype(int),
    )
    rows = ["".join("#" if s else "." for s in row) for row in sub.values[::-1]]
    nu, om = stability_map["nu"].values, stability_map["omega0"].values
    header = f"stable '#' / unstable '.'   ν {nu[0]:g}..{nu[-1]:g} (up), ω0 {om[0]:g}..{om[-1]:g}"
    return "\n".join([header, *rows])
