"""Every default is stated once, and every reader of it uses that one.

The configuration composed with no overrides must be the code's own defaults, field for
field (``DrillString()``, ``SolverOptions()``, each law's, the schemas of ``config.py``);
no preset of ``conf/`` restates a default of its schema; the label check's tolerances
are the same wherever they are a default (the configuration, ``checks``, the convergence
report); every setting has a unit and a long name in ``units.UNITS``.
"""

import dataclasses
import inspect
import math
from dataclasses import MISSING, fields
from pathlib import Path

import numpy as np
import pytest
import yaml

from drillsweep import checks, convergence, labels, storage, sweep
from drillsweep.cli import convergence as convergence_cli
from drillsweep.config import (
    CONFIG_DIR,
    GROUPS,
    SECTIONS,
    CheckConfig,
    GridConfig,
    OutputConfig,
    ParallelConfig,
    compose_config,
    law_schema,
    section,
)
from drillsweep.irregular import StatisticsOptions
from drillsweep.laws import LAWS
from drillsweep.parameters import DrillString, stationary_delay
from drillsweep.solver import SolverOptions
from drillsweep.units import PLANE_AXES, UNITS


def _default(cls, name):
    """The default of field ``name`` of the dataclass ``cls``."""
    spec = {f.name: f for f in fields(cls)}[name]
    return spec.default if spec.default_factory is MISSING else spec.default_factory()


def test_the_default_configuration_is_the_codes_defaults():
    cfg = compose_config()
    assert section(cfg, "solver") == dataclasses.asdict(SolverOptions())
    assert section(cfg, "drillstring") == dataclasses.asdict(DrillString())
    assert section(cfg, "grid") == dataclasses.asdict(GridConfig())
    assert section(cfg, "parallel") == dataclasses.asdict(ParallelConfig())
    assert section(cfg, "check") == dataclasses.asdict(CheckConfig())
    assert section(cfg, "axes") == {}
    output = OutputConfig(path=f"results/sweep/map_{cfg.model.name}.nc")  # resolved
    assert section(cfg, "output") == dataclasses.asdict(output)


@pytest.mark.parametrize("name", sorted(LAWS))
def test_each_models_configuration_is_its_laws_defaults(name):
    law = LAWS[name]
    assert section(compose_config(f"model={name}"), "model") == {
        "name": name,
        **dataclasses.asdict(law()),
    }


def test_the_label_checks_defaults_are_the_same_everywhere():
    cfg = compose_config()
    assert cfg.check.labels == checks.CHECK_MODE == checks.CHECK_MODES[0]
    assert cfg.check.kick_perturbation == checks.KICK_PERTURBATION
    amplitude, fraction = checks.AMPLITUDE_TOLERANCE, checks.FRACTION_TOLERANCE
    assert cfg.check.amplitude_tolerance == amplitude
    assert cfg.check.fraction_tolerance == fraction
    for function, rel, fraction_tol in (
        (checks.same_motion, "rel", "fraction_tol"),
        (checks.determination, "rel", "fraction_tol"),
        (checks.flag_attributes, "rel", "fraction_tol"),
        (convergence.compare, "rel", "fraction_tol"),
    ):
        parameters = inspect.signature(function).parameters
        assert parameters[rel].default == amplitude, function.__name__
        assert parameters[fraction_tol].default == fraction, function.__name__
    # drillsweep convergence takes its step and tolerances from the configuration
    parser = convergence_cli.parser()
    assert [parser.get_default(name) for name in ("dt", "rel", "fractions")] == [None] * 3


def test_a_sweep_takes_every_setting_from_the_configuration(tmp_path):
    overrides = ("grid=quick", "parallel.n_jobs=1", f"output.path={tmp_path}/m.nc")
    spec = sweep.sweep_spec(compose_config(*overrides))
    cfg = compose_config()
    parallel = (spec.backend, spec.tile_size, spec.address, spec.progress)
    assert parallel == (cfg.parallel.backend, cfg.parallel.tile_size, None, cfg.parallel.progress)
    assert cfg.parallel.address is None
    assert (spec.check, spec.kick_perturbation) == (cfg.check.labels, cfg.check.kick_perturbation)
    assert (spec.amplitude_tolerance, spec.fraction_tolerance) == (
        cfg.check.amplitude_tolerance,
        cfg.check.fraction_tolerance,
    )
    assert spec.refine == cfg.grid.refine
    assert spec.physics.solver == SolverOptions()
    # the spec restates no default: every field but the reruns' factors is given
    defaults = [f.name for f in fields(sweep.SweepSpec) if f.default is not MISSING]
    assert defaults == ["solver_factors", "stage"]
    assert spec.statistics == StatisticsOptions()


def test_the_label_rules_take_the_solvers_tolerances():
    solver = SolverOptions()
    for function in (labels.classify, labels.classify_many):
        parameters = inspect.signature(function).parameters
        assert parameters["stationary_tolerance"].default is inspect.Parameter.empty
        assert parameters["bounce_tolerance"].default is inspect.Parameter.empty
        assert parameters["decay_rate"].default == solver.decay_rate
        assert parameters["decay_ceiling"].default == solver.decay_ceiling
    candidates = inspect.signature(checks.candidates).parameters
    assert candidates["decay_ceiling"].default == solver.decay_ceiling


def _schema_of(path: Path):
    """The schema a preset of ``conf/`` extends (None for the top-level file)."""
    group = path.parent.name
    if group == "model":
        return law_schema(LAWS[path.stem])
    return GROUPS.get(group)


def _restated(values: dict, schema, where: str) -> list[str]:
    return [
        f"{where}.{name}: {value!r}"
        for name, value in values.items()
        if name in {f.name for f in fields(schema)} and value == _default(schema, name)
    ]


def test_no_preset_restates_a_default_of_its_schema():
    restated = []
    for path in sorted(CONFIG_DIR.rglob("*.yaml")):
        values = yaml.safe_load(path.read_text()) or {}
        values.pop("defaults", None)
        where = str(path.relative_to(CONFIG_DIR))
        schema = _schema_of(path)
        if schema is not None:
            restated += _restated(values, schema, where)
            continue
        # the top-level file, and experiments (package _global_): section by section
        for name, node in values.items():
            if name in SECTIONS and isinstance(node, dict):
                restated += _restated(node, SECTIONS[name], f"{where}:{name}")
    assert restated == []


def test_the_restated_default_check_sees_a_restated_default():
    assert _restated({"dt": 1e-3, "kick": 2.0}, GROUPS["solver"], "solver") == ["solver.dt: 0.001"]


def _settings() -> set[str]:
    """Every setting of every config group: ``section.field``."""
    keys = {f"{name}.{f.name}" for name, schema in SECTIONS.items() for f in fields(schema)}
    return keys | {f"model.{f.name}" for law in LAWS.values() for f in fields(law_schema(law))}


def test_every_setting_has_a_unit_and_a_long_name():
    missing = sorted(_settings() - set(UNITS))
    assert missing == []
    for key, (unit, long_name) in UNITS.items():
        assert isinstance(unit, str) and long_name, key


def test_the_units_table_holds_no_setting_that_is_gone():
    assert sorted(set(UNITS) - _settings()) == []


def test_the_plane_bounds_have_the_planes_units():
    for rows_columns in PLANE_AXES.values():
        for name, unit, _ in rows_columns:
            assert UNITS[f"grid.{name}_min"][0] == UNITS[f"grid.{name}_max"][0] == unit


def test_the_stationary_delay_is_one_function():
    ds = DrillString(n_blades=3)
    speeds = np.array([0.5, 2.0, 11.0])
    assert np.allclose(ds.stationary_delay(speeds), 2.0 * math.pi / (3 * speeds), rtol=1e-15)
    assert ds.stationary_delay(2.0) == stationary_delay(3, 2.0)
    for law in LAWS.values():
        state = law().stationary(ds, 2.0, 1e-3)
        assert state.delay == pytest.approx(ds.stationary_delay(2.0), rel=1e-15)


def test_the_settings_that_are_not_physics_are_one_list():
    from drillsweep.sweep import rundir

    assert rundir.NOT_PHYSICS is storage.NOT_PHYSICS


def test_the_sweep_fingerprints_with_the_one_numerics_digest():
    from drillsweep.numerics import cache
    from drillsweep.sweep import physics

    assert physics.NUMERICS_DIGEST == cache.PACKAGE_DIGEST
    assert not hasattr(physics, "NUMERICS_SOURCES") and not hasattr(physics, "numerics_digest")
    # labels are decided from the stored metrics when a map is built: a change of a rule
    # relabels saved tiles, so the rules are no part of the digest
    package = Path(storage.__file__).resolve().parent
    assert (package / "labels.py").resolve() not in {p.resolve() for p in cache.DIGESTED_FILES}
