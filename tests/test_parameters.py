"""Drill-string parameters: Table 1 derived quantities and validation of bad input."""

import math

import pytest

from drillsweep import DrillString, ParameterError
from drillsweep.laws.base import wear_flats


def test_lumped_mass_and_inertia_match_the_notes():
    ds = DrillString()
    assert ds.mass == pytest.approx(25_000 + 28_000 / 3, rel=1e-12)
    assert ds.mass == pytest.approx(34_333, rel=1e-4)
    assert ds.inertia == pytest.approx(115.33, rel=1e-4)


def test_natural_frequencies_and_frequency_ratio_of_table1():
    ds = DrillString()
    assert ds.axial_natural_frequency == pytest.approx(4.515, abs=5e-4)
    assert ds.torsional_natural_frequency == pytest.approx(2.855, abs=5e-4)
    assert round(ds.frequency_ratio, 2) == 1.58


def test_damping_and_friction_constants():
    ds = DrillString()
    assert ds.axial_damping == pytest.approx(2 * 0.1 * math.sqrt(7.0e5 * ds.mass))
    assert ds.torsional_damping == pytest.approx(2 * 0.1 * math.sqrt(940.0 * ds.inertia))
    assert wear_flats(ds).weight == pytest.approx(7776.0, rel=1e-12)  # σ a l
    assert wear_flats(ds).torque == pytest.approx(0.6 * 1.0 * 0.108 * 7776.0 / 2)
    assert wear_flats(DrillString(wear_flat_orientation=2.0)).torque == pytest.approx(
        2 * wear_flats(ds).torque
    )


def test_every_field_documents_its_unit():
    for name in DrillString.__dataclass_fields__:
        assert DrillString.unit(name)


@pytest.mark.parametrize(
    ("changes", "field", "allowed"),
    [
        ({"bha_mass": -1.0}, "drillstring.bha_mass", "(0, inf)"),
        ({"pipe_mass": -5.0}, "drillstring.pipe_mass", "[0, inf)"),
        ({"axial_stiffness": 0.0}, "drillstring.axial_stiffness", "(0, inf)"),
        ({"torsional_stiffness": -940.0}, "drillstring.torsional_stiffness", "(0, inf)"),
        ({"axial_damping_ratio": 1.0}, "drillstring.axial_damping_ratio", "[0, 1)"),
        ({"torsional_damping_ratio": -0.1}, "drillstring.torsional_damping_ratio", "[0, 1)"),
        ({"n_blades": 0}, "drillstring.n_blades", "[1, inf)"),
        ({"n_blades": 2.5}, "drillstring.n_blades", "integer"),
        ({"bit_radius": float("nan")}, "drillstring.bit_radius", "finite"),
        ({"rock_specific_energy": "hard"}, "drillstring.rock_specific_energy", "real"),
    ],
)
def test_bad_values_name_the_field_and_the_allowed_range(changes, field, allowed):
    with pytest.raises(ParameterError) as info:
        DrillString(**changes)
    message = str(info.value)
    assert field in message
    assert allowed in message


def test_integral_float_blade_count_is_accepted_as_int():
    assert DrillString(n_blades=3.0).n_blades == 3
    assert isinstance(DrillString(n_blades=3.0).n_blades, int)


def test_unknown_key_is_an_error_listing_the_known_keys():
    with pytest.raises(ParameterError, match=r"drillstring\.bit_diameter.*bit_radius"):
        DrillString.from_mapping({"bit_diameter": 0.2})


def test_replace_validates_again():
    with pytest.raises(ParameterError, match="drillstring.bit_radius"):
        DrillString().replace(bit_radius=-0.1)
