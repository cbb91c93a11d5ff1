"""The improved bit-rock law: cutter rows whose cutting forces carry a sawtooth (eqs. 13-17).

The bit face is split into K cutter rows at radii 0 = a_0 < a_1 < ... < a_K = a (evenly
spaced by default); row k cuts T_ck = (a_k² − a_{k−1}²) ε d S_ck / 2 and
W_ck = ξ ε (a_k − a_{k−1}) d S_ck, and S_ck is a sawtooth in the bit angle: it rises
linearly from 0 to 1 while the bit turns through Δα_k = 4 d / ((a_k + a_{k−1}) tan(ψ/2))
(eqs. 15-17), then a chip breaks and it restarts. Friction and switching are those of
eqs. 3 and 7-8, as in the original law (``original.py``).

Reading of the paper (docs/model.md): eq. 17 is implemented, not eq. 18 (which does not
follow from eqs. 13-14 with eq. 17). Its mean is 1/2, so it halves the mean cutting
force; ``sawtooth_peak = 2`` gives the mean-preserving variant. ``sawtooth = "unity"``
sets S ≡ 1 and goes through the same rows, their integrals and phases (except in steps
where every row takes its mean whole, below): it must reproduce the original law to
rounding, an invariant the tests check.

The sawtooth is far faster than any time step the string needs (Δα_k is a few
milliradians at d ≈ 0.2 mm): the kernel therefore uses the exact average of S_ck over
the angle the bit turns in each step, so the result converges as the step shrinks.
That average is a box filter, which passes a sawtooth's harmonics attenuated only as
1/m²: a row whose chips take a few steps or less still leaves an alias, and one that
falls near a lightly damped mode of the string (the regenerative mode near half the
blade-passing frequency) holds a deviation of 1-5e-3 d0 in cells that the linear
theory calls stable (docs/reproduction.md).

Reading of the paper (docs/model.md, reading 3): a row whose chips break faster than
``chip_cutoff`` f_c (16 Hz, four times the string's fastest mode, the regenerative one
near 4 Hz) acts by its mean force, the string being too slow to follow its chips: its
factor is a blend of the step average and S's mean over a chip, weighted by
clamp(f / f_c − 1, 0, 1) for f chips per second, all mean from 2 f_c. The cutoff is a
rate, not a number of steps, so the model is the same at every step and a map
converges as the step shrinks; at 1 ms the rows it keeps get 62 steps per chip or more.
``resolved_chip_steps`` R adds the same blend for rows whose chips take fewer than R
steps, a guard that only steps coarser than 1 / (R f_c) feel; ``chip_cutoff = 0`` and
``resolved_chip_steps = 0`` keep every row's exact step average, the full sawtooth of
eq. 17, whose answer needs steps of 15-60 µs (``drillsweep convergence``).

Stationary state (docs/model.md, reading 7): in uniform drilling every row's phase
advances uniformly, so each S_ck averages to half its peak and the mean cutting forces
are ``mean_factor`` = peak/2 times eq. 2's (peak × 1 with S ≡ 1). The run starts from
the stationary state of those mean forces (eq. 9 and the static twist with them), and
the linear theory linearises them (``coupling``: eq. 2's G times the mean factor; the
sawtooth itself is far faster than any mode of the string). ``stationary_state = eq2``
starts instead from the original law's stationary state, the reading of earlier
versions, under which an unperturbed run is kicked by the missing half of the cutting
force.
"""

import math
from dataclasses import dataclass

import numpy as np

from ..numerics.jit import leaf, part
from ..parameters import DrillString
from ..validation import check_choice, check_integer, check_real
from . import original
from .base import (
    BitRockLaw,
    eq2_cutting,
    inverse_of_eq10,
    law_parts,
    linear_cutting_coupling,
    scaled_eq2_state,
)

SAWTOOTH_SHAPES = ("sawtooth", "unity")
STATIONARY_STATES = ("mean_force", "eq2")
L_PEAK = original.N_LAW_PAR  # peak of S_ck, after the constants of eqs. 2-3
L_RESOLVED = L_PEAK + 1  # steps per chip from which a row's step average is used as it is
N_LAW_PAR = L_PEAK + 2
# the rows of the per-row table (``row_tables``) and of the phases' array
R_TORQUE, R_WEIGHT, R_ANGLE, R_DEPTH = 0, 1, 2, 3  # weights; chip angle per depth; inverse
R_TORQUE_HALF, R_WEIGHT_HALF, R_DEPTH_MIN = 4, 5, 6  # the weights times R_ANGLE / 2; min
N_ROW_TABLE = 7
PH_PHASE, PH_SCRATCH, PH_PENDING = 0, 1, 2  # rows' phases, scratch, pending advance ([2, 0])
# the rows ``_row_sums`` sums, as int64 values rather than literals, so that its two
# calls share one compilation
ROWS_OF_WEIGHTS = (np.int64(R_TORQUE), np.int64(R_WEIGHT))
ROWS_OF_HALVES = (np.int64(R_TORQUE_HALF), np.int64(R_WEIGHT_HALF))
# a longer step than dt is taken only where every row's chips are this much faster than
# the rate from which it acts by its mean force alone (``factors_are_steady``)
STEADY_MARGIN = 1.1


@leaf
def sawtooth_integral(progress, advance):
    """Twice the integral of frac(x) for x from ``progress`` (in [0, 1)) to ``progress + advance``.

    Uses 2 ∫_0^X frac(x) dx = floor(X) + frac(X)², with frac² − progress² factored, which
    keeps the rounding error of a small advance inside one chip near ulp, so that the
    mean (this divided by 2 × advance) errs by about ulp / advance.
    """
    end = progress + advance
    whole = np.floor(end)  # a float: no round trip through an integer
    frac = end - whole
    return whole + (frac - progress) * (frac + progress)


@leaf
def sawtooth_value(progress):
    """S at phase ``progress``: frac(x) is the phase itself."""
    return progress


@leaf
def sawtooth_mean_integral(advance):
    """Twice the integral of S's mean (1/2) over an advance: the advance itself."""
    return advance


@leaf
def unity_mean_integral(advance):
    """Twice the integral of S ≡ 1 over an advance."""
    return 2.0 * advance


@leaf
def unity_integral(progress, advance):
    """Twice the integral of S ≡ 1 over an advance: 2 × advance."""
    return 2.0 * advance


@leaf
def unity_value(progress):
    """S ≡ 1."""
    return 1.0


@part
def _row_sums(rows, torque_row, weight_row, phases):
    """(Σ_k rows[torque_row, k] s_k, Σ_k rows[weight_row, k] s_k), s_k = phases[PH_SCRATCH, k].

    Each sum is carried in two parts, the even rows' and the odd rows', added at the end:
    the factors are on the step's chain of dependent operations (its predicted angle ->
    the factors -> its accelerations), and two parts halve the additions that wait for
    one another (with the default 6 rows, 3 and an addition instead of 6). This changes
    the sums by rounding only.
    """
    n_rows = rows.shape[1]
    torque_even, torque_odd, weight_even, weight_odd = 0.0, 0.0, 0.0, 0.0
    for k in range(0, n_rows - 1, 2):
        torque_even += rows[torque_row, k] * phases[PH_SCRATCH, k]
        weight_even += rows[weight_row, k] * phases[PH_SCRATCH, k]
        torque_odd += rows[torque_row, k + 1] * phases[PH_SCRATCH, k + 1]
        weight_odd += rows[weight_row, k + 1] * phases[PH_SCRATCH, k + 1]
    if n_rows % 2:
        torque_even += rows[torque_row, n_rows - 1] * phases[PH_SCRATCH, n_rows - 1]
        weight_even += rows[weight_row, n_rows - 1] * phases[PH_SCRATCH, n_rows - 1]
    return torque_even + torque_odd, weight_even + weight_odd


def _row_parts(integral, value, step_averaged, step_mean):
    """The kernel functions of the rows for a sawtooth shape (integral and value of S)."""

    @part
    def factors(lp, rows, phases, turned, depth):
        """Row-averaged factors (torque, weight) over a step that turned ``turned`` rad.

        ``phases`` (3, K): row 0 holds each cutter row's phase at the start of the step,
        in [0, 1), once ``settle`` has moved it on by the advance ``advance`` keeps in
        ``phases[PH_PENDING, 0]``; row 1 is scratch space for the rows' integrals (or their S).
        A step that turns backward or is out of contact advances no row, and so does a
        step whose advance is below 1e-12 chips in some row (the factor is then S at the
        start).

        Row k advances by A_k = (turned / d) · rows[R_DEPTH, k] chips, and its mean S is its
        integral divided by A_k. A row contributes a blend of that mean and S's mean over
        a chip, weighted by clamp(R A_k − 1, 0, 1) for the law's ``blend_rate`` R (1 / (f_c
        dt) for the chip cutoff f_c): its exact step average from R steps per chip on,
        S's mean from R/2 steps per chip and faster (the module docstring).
        The torque factor Σ_k rows[0, k] · mean_k is therefore
        (d / turned) · Σ_k rows[4, k] · (2 × integral_k): one reciprocal for all rows.
        The integrals are computed in a loop of their own, with no sum carried from row
        to row, and the sums follow (``_row_sums``); split so, the step measured 5-8 %
        faster than with the sums inside the rows' loop. Where every row takes S's mean
        whole (R A_k ≥ 2 for all k: every step of a cell that does not come near stick,
        at the default chip cutoff), the factors are that mean times the peak, taken
        without the loop.
        """
        peak = lp[L_PEAK]
        resolved = lp[L_RESOLVED]
        n_rows = rows.shape[1]
        scale = turned * (1.0 / depth)
        if not (turned > 0.0 and depth > 0.0 and scale * rows[R_DEPTH_MIN, 0] > 1e-12):
            settle(rows, phases)
            for k in range(n_rows):
                phases[PH_SCRATCH, k] = value(phases[PH_PHASE, k])
            torque, weight = _row_sums(rows, ROWS_OF_WEIGHTS[0], ROWS_OF_WEIGHTS[1], phases)
            return peak * torque, peak * weight
        if resolved * scale * rows[R_DEPTH_MIN, 0] >= 2.0:
            # every row, the slowest too (rows[6]), advances 2 / R chips or more: each
            # takes S's mean whole, and the weights of rows 0 and 1 sum to one, so both
            # factors are the peak times S's mean over a chip, whatever the angle turned.
            # The sum over the rows below gives the same to rounding; this is exact, and
            # leaves the step's chain of dependent operations (its predicted angle ->
            # the factors -> its accelerations) without the rows' loop and sums
            full = peak * (0.5 * step_mean(1.0))
            return full, full
        settle(rows, phases)
        for k in range(n_rows):
            chips = scale * rows[R_DEPTH, k]
            exact = integral(phases[PH_PHASE, k], chips)
            blend = min(max(resolved * chips - 1.0, 0.0), 1.0)
            phases[PH_SCRATCH, k] = exact + blend * (step_mean(chips) - exact)
        torque, weight = _row_sums(rows, ROWS_OF_HALVES[0], ROWS_OF_HALVES[1], phases)
        inv_scale = peak * (depth / turned)
        return inv_scale * torque, inv_scale * weight

    @leaf
    def factors_are_steady(lp, rows, turned, depth):
        """Whether a step of dt that turns ``turned`` rad from a depth of cut ``depth``
        takes every row's S mean whole, with a margin (``STEADY_MARGIN``): ``factors``
        then returns S's mean times the peak, whatever the angle turned. Where this holds
        at every stored step of a longer step (``numerics/rk4.py``'s coarse step), the
        factors are constant over it, and the law is as smooth as eq. 2."""
        return (
            turned > 0.0
            and depth > 0.0
            and lp[L_RESOLVED] * (turned * (1.0 / depth)) * rows[R_DEPTH_MIN, 0]
            >= 2.0 * STEADY_MARGIN
        )

    return law_parts(
        start_phases=start_phases,
        switching=original.switching,
        bit_forces=original.bit_forces,
        holding_limits=original.holding_limits,
        cutting_per_depth=original.cutting_per_depth,
        factors=factors,
        factors_are_steady=factors_are_steady,
        advance=advance,
        STEP_AVERAGED=step_averaged,
    )


@leaf
def start_phases(lp, rows, phases):
    """Every row's phase at t = 0: one half, where S equals its mean.

    The force at t = 0 is then the mean force whose equilibrium the run starts from
    (``ImprovedLaw.stationary``); at phase 0 it would start without any cutting force.
    """
    for k in range(rows.shape[1]):
        phases[PH_PHASE, k] = 0.5
    phases[PH_PENDING, 0] = 0.0


# the chips of the slowest row after which ``advance`` moves the rows' phases on (the
# advance waits in ``phases[PH_PENDING, 0]`` until then). The rounding of that sum and of each
# move grows with the run: with the default 6 rows (the fastest breaking 11 times as
# many chips) a phase was off by about 1e-12 of a chip after 2 000 steps and 4e-12
# after 20 000 in a check against 80-bit arithmetic, where the advance of every row at
# every step stayed within 1e-13; either is far below anything the step resolves
PENDING_CHIPS = 100.0


@part
def advance(lp, rows, phases, turned, depth):
    """Move the rows' phases on by the angle turned forward in an accepted step.

    Row k advances by (turned / depth) · rows[R_DEPTH, k] chips: the sum over the steps of
    turned / depth is kept in ``phases[PH_PENDING, 0]``, and the phases (``phases[0]``) are moved
    on by it (``settle``) only where they are read, by ``factors`` where a row does not
    act by its mean, or once it reaches ``PENDING_CHIPS`` of the slowest row. Where
    every row acts by its mean (most of a map's steps) a step then adds one number
    instead of moving every row's phase; the phases differ from the row-by-row
    advance by rounding.
    """
    if turned <= 0.0 or depth <= 0.0:
        return
    pending = phases[PH_PENDING, 0] + turned * (1.0 / depth)
    phases[PH_PENDING, 0] = pending
    if pending * rows[R_DEPTH_MIN, 0] > PENDING_CHIPS:
        settle(rows, phases)


@part
def settle(rows, phases):
    """Move each row's phase (``phases[0]``) on by the advance ``advance`` kept."""
    pending = phases[PH_PENDING, 0]
    if pending != 0.0:
        for k in range(rows.shape[1]):
            x = phases[PH_PHASE, k] + pending * rows[R_DEPTH, k]
            phases[PH_PHASE, k] = x - np.floor(x)
        phases[PH_PENDING, 0] = 0.0


# the sawtooth's factors depend on the angle turned in the step, so the implicit step
# predicts that angle before its first look-up (STEP_AVERAGED); with S ≡ 1 they do not,
# and the step takes the original law's path through the iteration, so that the two can
# be compared to rounding
SAWTOOTH_PARTS = _row_parts(sawtooth_integral, sawtooth_value, True, sawtooth_mean_integral)
UNITY_PARTS = _row_parts(unity_integral, unity_value, False, unity_mean_integral)


@dataclass(frozen=True)
class ImprovedLaw(BitRockLaw):
    """Eqs. 13-17: ``n_rows`` cutter rows with the sawtooth of eq. 17."""

    n_rows: int = 6  # number of cutter rows K (not given by the paper)
    crushing_angle: float = 135.0  # rock crushing angle ψ [deg]
    sawtooth_peak: float = 1.0  # peak of S_ck [1]; 2 keeps the mean cutting force
    sawtooth: str = "sawtooth"  # "unity": S ≡ 1, for the invariant check
    stationary_state: str = "mean_force"  # or "eq2": the original law's (earlier versions)
    chip_cutoff: float = 16.0  # chip rate above which a row acts by its mean force [Hz]
    resolved_chip_steps: float = 16.0  # steps per chip from which a row is not blended [1]

    name = "improved"

    def __post_init__(self) -> None:
        check_integer("model.n_rows", self.n_rows, lower=1, upper=1000)
        check_real(
            "model.crushing_angle",
            self.crushing_angle,
            lower=0.0,
            upper=180.0,
            lower_open=True,
            upper_open=True,
            unit="deg",
        )
        check_real("model.sawtooth_peak", self.sawtooth_peak, lower=0.0, lower_open=True)
        check_choice("model.sawtooth", self.sawtooth, SAWTOOTH_SHAPES)
        check_choice("model.stationary_state", self.stationary_state, STATIONARY_STATES)
        check_real("model.chip_cutoff", self.chip_cutoff, lower=0.0, unit="Hz")
        check_real("model.resolved_chip_steps", self.resolved_chip_steps, lower=0.0, upper=1e6)

    @property
    def mean_factor(self) -> float:
        """The mean of the rows' factors in uniform drilling: peak/2 (peak with S ≡ 1)."""
        return self.sawtooth_peak * (0.5 if self.sawtooth == "sawtooth" else 1.0)

    def _start_factor(self) -> float:
        return self.mean_factor if self.stationary_state == "mean_force" else 1.0

    @property
    def parts(self):
        return SAWTOOTH_PARTS if self.sawtooth == "sawtooth" else UNITY_PARTS

    def kernel_key(self) -> str:
        return f"{self.name}-{self.sawtooth}"

    def row_radii(self, drillstring: DrillString) -> np.ndarray:
        """Radii a_0 = 0 < a_1 < ... < a_K = a of the evenly spaced rows [m], shape (K+1,)."""
        return np.linspace(0.0, drillstring.bit_radius, self.n_rows + 1)

    def row_tables(self, drillstring: DrillString) -> np.ndarray:
        """Per-row constants for the kernel, float64 array of shape (7, K).

        Row 0: torque weight (a_k² − a_{k−1}²)/a²; row 1: weight-on-bit weight
        (a_k − a_{k−1})/a; row 2: chip angle per unit depth, Δα_k / d
        = 4 / ((a_k + a_{k−1}) tan(ψ/2)) [rad/m]; row 3: its reciprocal [m/rad];
        rows 4 and 5: half the products of rows 0 and 1 with row 2 [rad/m], the weights
        with which ``factors`` sums the rows' integrals; row 6: the smallest value of
        row 3, in every column [m/rad]. Each is computed once, so that the kernel
        multiplies where it would otherwise divide, once per row and step. The weights
        of rows 0 and 1 each sum to one, so with S ≡ 1 the rows add up to eq. 2.
        """
        radii = self.row_radii(drillstring)
        a = drillstring.bit_radius
        tables = np.empty((N_ROW_TABLE, self.n_rows))
        tables[R_TORQUE] = np.diff(radii**2) / a**2
        tables[R_WEIGHT] = np.diff(radii) / a
        half_angle = math.radians(self.crushing_angle) / 2.0
        tables[R_ANGLE] = 4.0 / ((radii[1:] + radii[:-1]) * math.tan(half_angle))
        tables[R_DEPTH] = 1.0 / tables[R_ANGLE]
        tables[R_TORQUE_HALF] = 0.5 * tables[R_TORQUE] * tables[R_ANGLE]
        tables[R_WEIGHT_HALF] = 0.5 * tables[R_WEIGHT] * tables[R_ANGLE]
        tables[R_DEPTH_MIN] = tables[R_DEPTH].min()
        # the rows must cover the bit face from its axis to its radius: ``factors``
        # (where every row takes its mean) and ``mean_factor`` take each weight row to
        # sum to one
        for row, name in ((R_TORQUE, "torque"), (R_WEIGHT, "weight-on-bit")):
            if abs(tables[row].sum() - 1.0) > 1e-12:
                raise ValueError(
                    f"the cutter rows' {name} weights sum to {tables[row].sum():.15g}, not 1: "
                    "row_radii must run from 0 to the bit radius"
                )
        return tables

    def blend_rate(self, dt: float) -> float:
        """R of ``factors``: a row advancing A chips per step takes clamp(R A − 1, 0, 1) of
        S's mean in place of its step average.

        The cutoff f_c asks for R = 1 / (f_c dt), under which the weight is
        clamp(f / f_c − 1, 0, 1) for a row breaking f = A / dt chips per second, whatever
        the step; ``resolved_chip_steps`` asks for at least its own value, which only
        steps coarser than 1 / (f_c resolved_chip_steps) feel (3.9 ms by default).
        """
        by_cutoff = 1.0 / (self.chip_cutoff * dt) if self.chip_cutoff > 0.0 else 0.0
        return max(by_cutoff, self.resolved_chip_steps)

    def kernel_parameters(self, drillstring: DrillString, dt: float):
        lp = original.law_parameters(drillstring, N_LAW_PAR)
        lp[L_PEAK] = self.sawtooth_peak
        lp[L_RESOLVED] = self.blend_rate(dt)
        return lp, self.row_tables(drillstring)

    def stationary(self, drillstring: DrillString, rotation_speed: float, feed_velocity: float):
        """Eq. 9 and the static twist with the mean cutting forces (module docstring)."""
        factor = self._start_factor()
        return scaled_eq2_state(drillstring, rotation_speed, feed_velocity, factor)

    def feed_from_weight_on_bit(self, drillstring, weight_on_bit, rotation_speed):
        """The inverse of the weight-on-bit relation of ``stationary`` (eq. 10)."""
        weight_per_depth = self._start_factor() * eq2_cutting(drillstring).weight
        return inverse_of_eq10(drillstring, weight_on_bit, rotation_speed, weight_per_depth)

    def coupling(self, drillstring: DrillString, ratio):
        """Eq. 2's coupling G times the mean factor: the linearised mean cutting forces."""
        return linear_cutting_coupling(
            drillstring.n_blades,
            self.mean_factor * eq2_cutting(drillstring).weight,
            self.mean_factor * eq2_cutting(drillstring).torque,
            ratio,
        )
