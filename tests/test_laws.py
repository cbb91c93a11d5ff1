"""A third bit-rock law is one module and one config: shown with a toy law defined here.

The toy law cuts with forces c W_c and c T_c of eq. 2's, for a coefficient c: its own
kernel function (``factors``), stationary state, eq. 10 and linearisation. It is
registered, given a config, and swept through the same scheduler as the built-in laws;
with c = 1 its map is the original law's, cell for cell, and with another c its
unperturbed drilling is its own equilibrium and its linear theory is its own.
"""

from dataclasses import dataclass

import numpy as np
import pytest
import xarray as xr
from conftest import FAST, outputs
from hydra.core.config_store import ConfigStore
from numba import njit

from drillsweep import DrillString, rightmost_root, simulate, stationary_drilling
from drillsweep.config import register_law_config
from drillsweep.laws import LAWS, BitRockLaw, original, register_law
from drillsweep.laws.base import (
    eq2_cutting,
    inverse_of_eq10,
    linear_cutting_coupling,
    replace_parts,
    scaled_eq2_state,
    wear_flats,
)
from drillsweep.sweep import run

# each test compiles the toy law's kernel, a variant of its own
pytestmark = pytest.mark.slow

L_COEFFICIENT = original.N_LAW_PAR


@njit(inline="always")
def toy_factors(lp, rows, phases, turned, depth):
    """Both cutting forces scaled by the coefficient."""
    return lp[L_COEFFICIENT], lp[L_COEFFICIENT]


@dataclass(frozen=True)
class ToyLaw(BitRockLaw):
    """Eq. 2 with both cutting forces times ``coefficient``."""

    coefficient: float = 1.5

    name = "toy"
    parts = replace_parts(original.PARTS, factors=toy_factors)

    def kernel_parameters(self, drillstring, dt):
        lp = original.law_parameters(drillstring, original.N_LAW_PAR + 1)
        lp[L_COEFFICIENT] = self.coefficient
        return lp, np.zeros((7, 1))

    def stationary(self, drillstring, rotation_speed, feed_velocity):
        return scaled_eq2_state(drillstring, rotation_speed, feed_velocity, self.coefficient)

    def feed_from_weight_on_bit(self, drillstring, weight_on_bit, rotation_speed):
        w = self.coefficient * eq2_cutting(drillstring).weight
        return inverse_of_eq10(drillstring, weight_on_bit, rotation_speed, w)

    def coupling(self, drillstring, ratio):
        c = self.coefficient
        return linear_cutting_coupling(
            drillstring.n_blades,
            c * eq2_cutting(drillstring).weight,
            c * eq2_cutting(drillstring).torque,
            ratio,
        )


@pytest.fixture(scope="module", autouse=True)
def toy_registered():
    register_law(ToyLaw)
    register_law_config(ToyLaw, as_option=True)  # the config: model=toy
    yield
    LAWS.pop("toy")
    repository = ConfigStore.instance().repo["model"]
    for name in ("toy.yaml", "toy_schema.yaml"):
        repository.pop(name, None)


def _sweep(composer, tmp_path, name, *overrides):
    cfg = composer(*FAST, "parallel.n_jobs=1", *outputs(tmp_path, name), *overrides)
    stability_map, summary, spec = run(cfg)
    return stability_map, summary, spec


def test_a_registered_toy_law_sweeps_like_a_built_in_one(composer, tmp_path):
    toy, summary, spec = _sweep(composer, tmp_path, "toy", "model=toy", "model.coefficient=1.0")
    assert spec.physics.law == ToyLaw(coefficient=1.0)
    assert toy.attrs["model"] == "toy" and "coefficient: 1.0" in toy.attrs["config_yaml"]
    assert summary.computed_points == toy.label.size > 1
    # c = 1 is eq. 2: the map is the original law's. The two kernels round differently
    # (the toy's factor is a value, the original's a constant one), which the stick band
    # (ω0 < 2) and the chattering rest of the oscillating cells amplify; so the labels
    # are compared where the numerics decide them, and the amplitudes where the motion
    # is smooth
    reference, _, _ = _sweep(composer, tmp_path, "original", "model=original")
    decided = toy.omega0 >= 2
    xr.testing.assert_equal(toy.label.where(decided), reference.label.where(decided))
    smooth = reference.label == 0
    assert int(smooth.sum()) >= 5
    for name in ("rotation_speed_amplitude", "depth_of_cut_mean", "penetration_rate"):
        xr.testing.assert_allclose(
            toy[name].where(smooth), reference[name].where(smooth), rtol=1e-6
        )
    # its linear theory, from its own coupling, is in its map
    xr.testing.assert_allclose(toy.linear_growth_rate, reference.linear_growth_rate)


def test_the_toy_law_starts_from_its_own_equilibrium_and_has_its_own_linear_theory():
    law, ds, point = ToyLaw(coefficient=1.7), DrillString(), (7.336, 0.6416)
    run_ = simulate(*point, law, kick=1.0, duration=2.0, window=1.0, early_stop=False)
    steady = stationary_drilling(*point, ds, law)
    assert steady.weight_on_bit > stationary_drilling(*point, ds).weight_on_bit
    speed = run_.attrs["rotation_speed_top"]
    assert np.max(np.abs(run_.rotation_speed.values / speed - 1)) < 1e-9
    assert np.max(np.abs(run_.depth_of_cut.values / steady.depth_of_cut - 1)) < 1e-9
    # the kernel's weight on bit is the law's stationary one (eq. 9 with c W_c)
    cutting = run_.weight_on_bit.values - wear_flats(ds).weight
    assert np.allclose(cutting, steady.cutting_weight, rtol=1e-9)
    assert law.feed_from_weight_on_bit(ds, steady.weight_on_bit, speed) == pytest.approx(
        steady.feed_velocity, rel=1e-12
    )
    # a stiffer rock moves the rightmost root: the law's coupling reaches the theory
    assert rightmost_root(*point, law=law) != pytest.approx(rightmost_root(*point))
