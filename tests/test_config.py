"""Hydra configuration: every config composes, overrides reach the objects, bad keys fail."""

import dataclasses

import pytest
from hydra.errors import ConfigCompositionException

from drillsweep import DrillString, ParameterError
from drillsweep.config import CONFIG_DIR, drillstring_from_config


def test_every_drillstring_option_composes_and_instantiates(composer):
    for option in sorted(p.stem for p in (CONFIG_DIR / "drillstring").glob("*.yaml")):
        cfg = composer(f"drillstring={option}")
        assert isinstance(drillstring_from_config(cfg.drillstring), DrillString)


def test_table1_yaml_mirrors_the_dataclass_defaults(composer):
    from_yaml = drillstring_from_config(composer().drillstring)
    assert dataclasses.asdict(from_yaml) == pytest.approx(dataclasses.asdict(DrillString()))


def test_override_reaches_the_drillstring(composer):
    cfg = composer("drillstring.n_blades=3", "drillstring.wear_flat_orientation=0.5")
    ds = drillstring_from_config(cfg.drillstring)
    assert ds.n_blades == 3 and ds.wear_flat_orientation == 0.5


def test_unknown_key_fails_at_composition(composer):
    with pytest.raises(ConfigCompositionException, match="drillstring.bit_diameter"):
        composer("drillstring.bit_diameter=0.2")


def test_wrong_type_fails_at_composition(composer):
    with pytest.raises(ConfigCompositionException, match="drillstring.n_blades"):
        composer("drillstring.n_blades=2.5")


def test_out_of_range_value_names_the_field(composer):
    cfg = composer("drillstring.bha_mass=-1")
    with pytest.raises(ParameterError, match=r"drillstring\.bha_mass = -1.0 \[kg\]"):
        drillstring_from_config(cfg.drillstring)


def test_unknown_group_option_fails(composer):
    with pytest.raises(ConfigCompositionException, match="drillstring"):
        composer("drillstring=table9")
