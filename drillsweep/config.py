"""Hydra structured configs: one dataclass per config group, registered in the ConfigStore.

The YAML files in ``conf/`` extend these schemas, so a misspelt key or a value of the
wrong type is an error at composition time (struct mode; ``compose_config`` reports it
in one line, ``ConfigurationError``); ranges are checked when the config is turned into
the objects that do the work (``sweep_spec``), before any simulation starts.

Every default is stated once: the physics' in the frozen objects the groups mirror
(``DrillString``, ``SolverOptions``, the laws), the others' in the schemas below, and a
preset of ``conf/`` sets only what differs from them (``tests/test_defaults.py``);
``drillsweep --cfg job`` prints the composed configuration.

Groups: ``model`` (original, improved), ``drillstring`` (table1), ``grid`` (default,
fig5, quick, wob_rpm), ``solver`` (default), ``parallel`` (local, dask), and ``output``.
"""

import dataclasses
import difflib
import re
from dataclasses import MISSING, dataclass, field, fields, make_dataclass
from pathlib import Path
from typing import Any

from hydra.core.config_store import ConfigStore
from hydra.errors import ConfigCompositionException
from omegaconf import DictConfig, OmegaConf

from .checks import AMPLITUDE_TOLERANCE, CHECK_MODE, FRACTION_TOLERANCE, KICK_PERTURBATION
from .irregular import StatisticsOptions
from .laws import LAWS
from .parameters import DrillString
from .solver import SolverOptions
from .validation import ParameterError

CONFIG_DIR = Path(__file__).resolve().parent.parent / "conf"


def _mirror(name: str, frozen_class, extra=()):
    """A mutable dataclass with the fields and defaults of ``frozen_class``.

    The physics objects are frozen and validate themselves; their config groups mirror
    them field for field, so the two cannot drift apart.
    """
    specs = [*extra] + [
        (spec.name, spec.type, field(default=spec.default)) for spec in fields(frozen_class)
    ]
    return make_dataclass(name, specs)


DrillStringConfig = _mirror("DrillStringConfig", DrillString)
SolverConfig = _mirror("SolverConfig", SolverOptions)
# the stick band's stage (drillsweep/irregular.py), run with the label check
StatisticsConfig = _mirror("StatisticsConfig", StatisticsOptions)


def law_schema(law_class):
    """The config schema of a bit-rock law: ``name`` and the law's options."""
    return _mirror(
        f"{law_class.__name__}Config", law_class, [("name", str, field(default=law_class.name))]
    )


def register_law_config(law_class, *, as_option: bool = False) -> None:
    """Store ``model/<name>_schema`` (what ``conf/model/<name>.yaml`` extends).

    ``as_option`` also stores it as the option ``model=<name>`` itself, for a law whose
    config is not a file of ``conf/`` (a law defined in a script or a test).
    """
    store = ConfigStore.instance()
    store.store(group="model", name=f"{law_class.name}_schema", node=law_schema(law_class))
    if as_option:
        store.store(group="model", name=law_class.name, node=law_schema(law_class))


@dataclass
class GridConfig:
    """The plane to map (inclusive bounds, linear spacing): ω0–ν, or W0–rpm (axes.py).

    The defaults are the default map (``grid=default``): the ω0–ν plane over Table 2's
    three points and the experiment point (ω0 = 6, ν = 1) with margin, 47 × 50 points,
    and for ``plane = wob_rpm`` (``grid=wob_rpm``) the driller's plane over Table 2's
    points (80-251 rpm, 8.2-10.9 kN) and the experiment point (164 rpm, 8.5-9.2 kN) with
    margin, above the weight the wear flats carry (W_f = 7.78 kN), 31 × 29 points.
    """

    plane: str = "omega0_nu"  # or "wob_rpm", the driller's plane
    omega0_min: float = 0.5
    omega0_max: float = 12.0
    n_omega0: int = 47  # step 0.25
    nu_min: float = 0.05
    nu_max: float = 2.5
    n_nu: int = 50  # step 0.05
    weight_on_bit_min: float = 8.0  # [kN]
    weight_on_bit_max: float = 20.0  # [kN]
    n_weight_on_bit: int = 31  # step 0.4 kN
    rotary_speed_min: float = 20.0  # [rpm]
    rotary_speed_max: float = 300.0  # [rpm]
    n_rotary_speed: int = 29  # step 10 rpm
    refine: int = 0  # levels of adaptive refinement (refine.py); 0: every point simulated


@dataclass
class ParallelConfig:
    """Where the tiles run: joblib's process workers on this machine (``loky``), or Dask
    (``dask``): a LocalCluster, or an existing scheduler at ``address``."""

    backend: str = "loky"
    n_jobs: int = 2  # worker processes (of the LocalCluster with dask; ignored with an address)
    tile_size: int = 32  # points per task; tiles interleave the plane so that costs even out
    address: str | None = None  # Dask scheduler, e.g. tcp://HOST:PORT; None: LocalCluster
    progress: bool = True


@dataclass
class CheckConfig:
    """Which labels are checked for being decided by the model (``drillsweep/checks.py``).

    A cell's label is determined when it comes out the same at dt/2 and with the kick
    changed by ``kick_perturbation`` (relative); a cell that does not settle must also
    keep its amplitudes (relative) and its stick, rest and bounce fractions (of the
    window) within the tolerances. ``labels``: ``all`` checks every cell, ``candidates``
    only the cells whose label could change, ``off`` none (the map has no flag).
    """

    labels: str = CHECK_MODE  # candidates | all | off
    kick_perturbation: float = KICK_PERTURBATION
    amplitude_tolerance: float = AMPLITUDE_TOLERANCE
    fraction_tolerance: float = FRACTION_TOLERANCE


@dataclass
class OutputConfig:
    """Where results go: the final map and the directory of finished tiles."""

    path: str = "results/sweep/map_${model.name}.nc"  # the NetCDF map written at the end
    run_dir: str = "results/sweep/runs"  # finished tiles, kept for resuming
    overwrite: bool = False  # replace an existing file that is not a drillsweep map


@dataclass
class Config:
    """Top-level schema; groups are filled by the defaults list of ``conf/config.yaml``."""

    model: Any = MISSING  # the schema of the chosen law (``law_schema``)
    drillstring: DrillStringConfig = MISSING  # type: ignore[valid-type]
    grid: GridConfig = MISSING
    solver: SolverConfig = MISSING  # type: ignore[valid-type]
    parallel: ParallelConfig = MISSING
    output: OutputConfig = field(default_factory=OutputConfig)
    check: CheckConfig = field(default_factory=CheckConfig)
    statistics: StatisticsConfig = field(default_factory=StatisticsConfig)  # type: ignore[valid-type]
    # parameter axes: {section: {key: [values]}}, e.g. axes.model.crushing_angle=[120,135]
    axes: dict[str, Any] = field(default_factory=dict)


GROUPS = {
    "drillstring": DrillStringConfig,
    "grid": GridConfig,
    "solver": SolverConfig,
    "parallel": ParallelConfig,
}


def register_configs() -> None:
    """Register the schemas that the YAML files in ``conf/`` extend."""
    store = ConfigStore.instance()
    store.store(name="config_schema", node=Config)
    for group, schema in GROUPS.items():
        store.store(group=group, name=f"{group}_schema", node=schema)
    for law_class in LAWS.values():
        register_law_config(law_class)


class ConfigurationError(ParameterError, ConfigCompositionException):
    """A configuration that does not compose: a key that is not a setting, a value of
    the wrong type, an unknown preset, an override Hydra cannot read.

    Its message is one line that names the key (and the nearest setting, where one is
    near). It is a ``ParameterError``, which the command lines report in one line with
    exit status 2, and Hydra's ``ConfigCompositionException``.
    """

    def __init__(self, field: str, message: str):
        Exception.__init__(self, message)
        self.field, self.value, self.allowed = field, None, message


def compose_config(*overrides: str) -> DictConfig:
    """The configuration ``drillsweep OVERRIDES`` runs, composed without running it.

    Raises ``ConfigurationError`` where it does not compose, or holds a key that is not
    a setting (``check_settings``) or an internal ``*_schema`` option.
    """
    return compose_configs([overrides])[0]


def compose_configs(jobs) -> list[DictConfig]:
    """``compose_config`` of each list of overrides in ``jobs`` (a multirun's jobs)."""
    from hydra import compose, initialize_config_dir
    from hydra.errors import HydraException
    from omegaconf import open_dict
    from omegaconf.errors import OmegaConfBaseException

    composed = []
    with initialize_config_dir(config_dir=str(CONFIG_DIR), version_base=None):
        for overrides in jobs:
            try:
                cfg = compose("config", overrides=list(overrides), return_hydra_config=True)
            except (HydraException, OmegaConfBaseException) as error:
                raise configuration_error(error) from error
            check_choices(cfg.hydra.runtime.choices)
            with open_dict(cfg):  # as compose(return_hydra_config=False) returns it
                del cfg["hydra"]
            check_settings(cfg)
            composed.append(cfg)
    return composed


def presets(group: str) -> list[str]:
    """The options of a config group (its files in ``conf/``; no ``*_schema``)."""
    return sorted(path.stem for path in (CONFIG_DIR / group.lstrip("+")).glob("*.yaml"))


def preset_error(group: str, option: str) -> ConfigurationError:
    """``group=option`` names no preset: the presets, and the nearest."""
    options = presets(group)
    message = str(ParameterError(group, option, f"a preset: {', '.join(options)}"))
    nearest = difflib.get_close_matches(str(option), options, n=1)
    if nearest:
        message += f"; did you mean {group}={nearest[0]}?"
    return ConfigurationError(group, message)


def check_choices(choices) -> None:
    """Refuse an internal ``*_schema`` option chosen as a preset (``model=original_schema``)."""
    for group, choice in choices.items():
        if isinstance(choice, str) and choice.endswith("_schema") and "/" not in group:
            raise preset_error(group, choice)


# the sections whose keys are a schema's fields (``model``'s are the chosen law's)
SECTIONS = {
    **GROUPS,
    "output": OutputConfig,
    "check": CheckConfig,
    "statistics": StatisticsConfig,
}


def _schema_fields(cfg, section: str) -> set[str] | None:
    """The settings of a section: its schema's fields (None where it has no schema)."""
    if section == "model":
        law = LAWS.get(OmegaConf.select(cfg, "model.name"))
        return None if law is None else {spec.name for spec in fields(law_schema(law))}
    return {spec.name for spec in fields(SECTIONS[section])} if section in SECTIONS else None


def check_settings(cfg: DictConfig) -> None:
    """Raise ``ConfigurationError`` for a key of ``cfg`` that is not a setting.

    Hydra refuses a misspelt key unless it is added with ``+`` (``+solver.dtt=1``), which
    the schemas cannot refuse; this does, naming the nearest setting.
    """
    top = [spec.name for spec in fields(Config)]
    settings = [
        f"{section}.{name}" for section in top for name in _schema_fields(cfg, section) or ()
    ]
    for key in cfg:
        if key not in top:
            raise not_a_setting(str(key), top, settings)
    for section in top:
        names = _schema_fields(cfg, section)
        node = cfg.get(section)
        if names is None or not isinstance(node, DictConfig):
            continue
        for key in node:
            if key not in names:
                model = OmegaConf.select(cfg, "model.name")
                raise not_a_setting(f"{section}.{key}", names, settings, model)


def not_a_setting(full_key: str, siblings, settings, model: str | None = None):
    """The error of a key that is not a setting: ``solver.dtt is not a setting; did you
    mean solver.dt?``. ``siblings`` are the settings of its section (or the sections, for
    a key at the top), ``settings`` every ``section.name``; ``model`` the chosen law."""
    parent, _, name = full_key.rpartition(".")
    prefix = f"{parent}." if parent else ""
    siblings = sorted(str(key) for key in siblings)
    elsewhere = {}  # the settings of other sections, by name
    for key in settings:
        if key != full_key and not key.startswith(prefix or "\0"):
            elsewhere.setdefault(key.rpartition(".")[2], key)
    message = f"{full_key} is not a setting"
    others = []
    if parent == "model" and model is not None:  # another law's option
        others = sorted(law for law, cls in LAWS.items() if name in {f.name for f in fields(cls)})
    if others:
        message += f" of model={model} (it is one of model={', model='.join(others)})"
        return ConfigurationError(full_key, message)
    # the nearest: a setting of its section spelt alike (or that begins with it), the
    # same name in another section, a name spelt alike in another section
    nearest = difflib.get_close_matches(name, siblings, n=1)
    nearest = [prefix + key for key in nearest or [k for k in siblings if k.startswith(name)]]
    if not nearest and name in elsewhere:
        nearest = [elsewhere[name]]
    nearest = nearest or [elsewhere[k] for k in difflib.get_close_matches(name, elsewhere, n=1)]
    if nearest:
        message += f"; did you mean {nearest[0]}?"
    else:
        message += f"; the settings of {parent}: " if parent else "; the sections: "
        message += ", ".join(siblings)
    return ConfigurationError(full_key, message)


# what a value of a schema's field type must be, in the words of ParameterError
_KINDS = {float: "a real number", int: "an integer", bool: "true or false", str: "a string"}


def configuration_error(error: Exception) -> ConfigurationError:
    """Hydra's or OmegaConf's error of a composition as one line naming the key."""
    from hydra.errors import MissingConfigException
    from omegaconf.errors import ConfigAttributeError, ConfigKeyError, ValidationError

    cause = error.__cause__ if error.__cause__ is not None else error
    full_key = getattr(cause, "full_key", None)
    parent = getattr(cause, "parent_node", None)
    reason = str(getattr(cause, "msg", "") or cause).splitlines()[0] if str(cause) else ""
    if (
        isinstance(cause, ConfigAttributeError | ConfigKeyError)
        and full_key
        and " not in " in reason
    ):
        root = parent._get_root() if parent is not None else None
        siblings = [k for k in (parent or {}) if k != "hydra"]
        settings = [] if root is None else _dotted_settings(root)
        model = None if root is None else OmegaConf.select(root, "model.name", default=None)
        return not_a_setting(full_key, siblings, settings, model)
    if isinstance(cause, ValidationError) and full_key:
        found = re.match(r"Value '(.*)' (of type|is not)", reason, re.DOTALL)
        kind = _field_kind(getattr(cause, "object_type", None), str(getattr(cause, "key", "")))
        if found and kind:
            return ConfigurationError(
                full_key, str(ParameterError(full_key, _value(found[1]), kind))
            )
        return ConfigurationError(full_key, f"{full_key}: {reason}")
    if isinstance(error, MissingConfigException):
        found = re.search(r"Could not find '([\w+]+)/([^']*)'", str(error))
        if found and presets(found[1]):
            return preset_error(*found.groups())
    lines = []
    for line in str(error).splitlines():
        if line.startswith(("Config search path", "Available options")):
            break
        if line.strip() and not line.startswith("See https"):
            lines.append(line.strip())
    if error.__cause__ is not None and reason:
        lines.append(reason)
    message = ": ".join(lines[:1] + ["; ".join(lines[1:])] if len(lines) > 1 else lines)
    return ConfigurationError("", message or type(error).__name__)


def _dotted_settings(root) -> list[str]:
    """``section.name`` of every setting of a composed configuration (``hydra`` aside)."""
    return [
        f"{section}.{name}"
        for section, node in root.items_ex(resolve=False)
        if section != "hydra" and isinstance(node, DictConfig)
        for name in node
    ]


def _field_kind(schema, name: str) -> str | None:
    """What a value of field ``name`` of the dataclass ``schema`` must be, or None."""
    if not dataclasses.is_dataclass(schema):
        return None
    types = {spec.name: spec.type for spec in fields(schema)}
    return _KINDS.get(types.get(name))


def _value(text: str):
    """The value of an override as YAML reads it (2.5, not '2.5'), else its text."""
    import yaml

    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def section(cfg: DictConfig, name: str) -> dict:
    """A config section as a plain, resolved dict."""
    return OmegaConf.to_container(cfg[name], resolve=True)  # type: ignore[return-value]


def drillstring_from_config(section_cfg: DictConfig) -> DrillString:
    """Validated DrillString from the ``drillstring`` config section."""
    return DrillString.from_mapping(OmegaConf.to_container(section_cfg, resolve=True))


register_configs()
