"""Hydra structured configs: one dataclass per config group, registered in the ConfigStore.

The YAML files in ``conf/`` extend these schemas, so a misspelt key or a value of the
wrong type is an error at composition time (struct mode); ranges are checked when the
config is turned into the objects that do the work (``sweep_spec``), before any
simulation starts.

Groups: ``model`` (original, improved), ``drillstring`` (table1), ``grid`` (default,
fig5, quick, wob_rpm), ``solver`` (default), ``parallel`` (local, dask), and ``output``.
"""

from dataclasses import MISSING, dataclass, field, fields, make_dataclass
from pathlib import Path
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import DictConfig, OmegaConf

from .laws import LAWS
from .parameters import DrillString
from .solver import SolverOptions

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
    """The plane to map (inclusive bounds, linear spacing): ω0–ν, or W0–rpm (axes.py)."""

    plane: str = "omega0_nu"  # or "wob_rpm", the driller's plane
    omega0_min: float = 0.5
    omega0_max: float = 12.0
    n_omega0: int = 47
    nu_min: float = 0.05
    nu_max: float = 2.5
    n_nu: int = 50
    weight_on_bit_min: float = 8.0  # [kN]
    weight_on_bit_max: float = 20.0  # [kN]
    n_weight_on_bit: int = 31
    rotary_speed_min: float = 20.0  # [rpm]
    rotary_speed_max: float = 300.0  # [rpm]
    n_rotary_speed: int = 29
    refine: int = 0  # levels of adaptive refinement (refine.py); 0: every point simulated


@dataclass
class ParallelConfig:
    """Where the tiles run: joblib's process workers (``loky``) or Dask (``dask``)."""

    backend: str = "loky"
    n_jobs: int = 2
    tile_size: int = 32  # grid points per task
    address: str | None = None  # Dask scheduler, e.g. tcp://HOST:PORT; None: LocalCluster
    progress: bool = True


@dataclass
class CheckConfig:
    """Which labels are checked for being decided by the model (``drillsweep/checks.py``)."""

    labels: str = "candidates"  # all | candidates | off
    kick_perturbation: float = 1.0e-6  # relative change of the kick in the second run
    amplitude_tolerance: float = 0.03  # how far the reruns' amplitudes may move (relative)
    fraction_tolerance: float = 0.03  # and their stick, rest and bounce fractions


@dataclass
class OutputConfig:
    """Where results go: the final map and the directory of finished tiles."""

    path: str = "results/sweep/map_${model.name}.nc"
    run_dir: str = "results/sweep/runs"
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


def compose_config(*overrides: str) -> DictConfig:
    """The configuration ``drillsweep OVERRIDES`` runs, composed without running it."""
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(config_dir=str(CONFIG_DIR), version_base=None):
        return compose("config", overrides=list(overrides))


def section(cfg: DictConfig, name: str) -> dict:
    """A config section as a plain, resolved dict."""
    return OmegaConf.to_container(cfg[name], resolve=True)  # type: ignore[return-value]


def drillstring_from_config(section_cfg: DictConfig) -> DrillString:
    """Validated DrillString from the ``drillstring`` config section."""
    return DrillString.from_mapping(OmegaConf.to_container(section_cfg, resolve=True))


register_configs()
