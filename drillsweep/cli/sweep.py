"""``drillsweep [overrides]`` (or ``python -m drillsweep``): one sweep configured by Hydra.

Examples::

    drillsweep                                       # default grid, improved model
    drillsweep grid.n_omega0=200 model=original
    drillsweep -m model=original,improved            # both models (Hydra multirun)
    drillsweep parallel=dask parallel.address=tcp://HOST:PORT

Warnings and the summary are printed on one line each and written to a log beside the
map (``output.path`` with the suffix ``.log``); Hydra writes no folders of its own.
"""

import logging
import sys
import warnings
from pathlib import Path

import hydra
from omegaconf import DictConfig

from ..config import CONFIG_DIR
from ..validation import ParameterError

log = logging.getLogger("drillsweep")
log.addHandler(logging.NullHandler())  # the log file only; stderr gets the one-line messages
log.propagate = False


def _one_line_warnings() -> None:
    """Warnings as one line each, ``drillsweep: warning: ...``, also into the log."""

    def show(message, category, filename, lineno, file=None, line=None):
        text = " ".join(str(message).split())
        print(f"drillsweep: warning: {text}", file=sys.stderr)
        log.warning(text)

    warnings.showwarning = show


def _log_beside(map_path: Path) -> logging.Handler | None:
    """Append the sweep's log to ``map_path`` with the suffix .log."""
    try:
        path = Path(map_path).with_suffix(".log")
        path.parent.mkdir(parents=True, exist_ok=True)
        handler = logging.FileHandler(path)
    except (OSError, ValueError):
        return None  # the sweep itself reports an unwritable output, naming the field
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
    log.addHandler(handler)
    log.setLevel(logging.INFO)
    return handler


def _refuse_schemas() -> None:
    """The internal ``*_schema`` options are not presets: refuse ``model=original_schema``."""
    from hydra.core.hydra_config import HydraConfig

    from ..config import check_choices

    check_choices(HydraConfig.get().runtime.choices)


def _fail(message: str, status: int) -> None:
    print(f"drillsweep: {message}", file=sys.stderr)
    log.error(message)
    sys.exit(status)


@hydra.main(config_path=str(CONFIG_DIR), config_name="config", version_base=None)
def main(cfg: DictConfig) -> None:
    from ..sweep import terminate_as_interrupt

    try:
        with terminate_as_interrupt():  # a SIGTERM at any moment ends as Ctrl-C does
            _sweep(cfg)
    except KeyboardInterrupt:
        _fail(
            "interrupted; every finished tile is saved, run the same command again to resume",
            130,
        )


# maps written by the jobs of this process's multirun: no job overwrites another's
_WRITTEN: set[Path] = set()


def _swept_keys(argv) -> list[str]:
    """The keys and groups a multirun sweeps (Hydra's own parser), ``model`` aside."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    try:  # Hydra's own flags (-m, --multirun, ...) are not overrides
        overrides = OverridesParser.create().parse_overrides(
            [arg for arg in argv if not arg.startswith("-")]
        )
    except Exception:  # noqa: BLE001 - Hydra reports a bad override itself
        return []
    return [
        o.key_or_group
        for o in overrides
        if o.is_sweep_override()
        and o.key_or_group != "model"
        and not o.key_or_group.startswith("hydra")
    ]


def _job_value(cfg: DictConfig, key: str) -> str:
    """A short text for the value of a swept key in this job: a group's choice, a
    number or a word as it is, anything else (a list, a section) by a digest."""
    import hashlib

    from hydra.core.hydra_config import HydraConfig
    from omegaconf import OmegaConf

    choices = HydraConfig.get().runtime.choices
    if key in choices:
        return str(choices[key])
    value = OmegaConf.select(cfg, key)
    if isinstance(value, int | float | str) and len(str(value)) <= 32 and "/" not in str(value):
        return str(value)
    text = OmegaConf.to_yaml(value) if OmegaConf.is_config(value) else repr(value)
    return hashlib.sha256(text.encode()).hexdigest()[:8]


def _job_output_path(cfg: DictConfig) -> None:
    """In a multirun, name each job's map by the values of the keys swept besides the
    model (``map_improved-crushing_angle-120.nc``), unless ``output.path`` is given;
    refuse a job whose map another job of the run wrote."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode
    from omegaconf import open_dict

    if HydraConfig.get().mode != RunMode.MULTIRUN:
        return
    argv = sys.argv[1:]
    given = any(a.partition("=")[0].lstrip("+~") == "output.path" for a in argv)
    swept = _swept_keys(argv)
    path = Path(cfg.output.path)
    if swept and not given:
        parts = [f"{k.rsplit('.', 1)[-1]}-{_job_value(cfg, k)}" for k in swept]
        with open_dict(cfg):
            cfg.output.path = str(path.with_name(f"{path.stem}-{'-'.join(parts)}{path.suffix}"))
    target = Path(cfg.output.path).resolve()
    if target in _WRITTEN:
        raise ParameterError(
            "output.path",
            cfg.output.path,
            "a map of its own for each job of a multirun (another job of this run wrote "
            "it; interpolate the swept keys, e.g. output.path=map_${model.crushing_angle}.nc)",
        )
    _WRITTEN.add(target)


def _sweep(cfg: DictConfig) -> None:
    from ..sweep import SweepError, run, sweep_spec

    _one_line_warnings()
    handler = None
    try:
        _refuse_schemas()
        _job_output_path(cfg)
        spec = sweep_spec(cfg)  # everything validated before a log or a tile is written
        handler = _log_beside(spec.output_path)
        log.info("sweep started: %s", " ".join(sys.argv[1:]) or "(defaults)")
        stability_map, summary, spec = run(cfg, spec=spec)
    except ParameterError as error:
        _fail(f"invalid configuration: {error}", 2)
    except SweepError as error:
        _fail(str(error), 1)
    finally:
        if handler is not None:
            handler.flush()
    for line in (str(summary), f"map written to {spec.output_path} (tiles in {spec.run_dir})"):
        print(line)
        log.info(line)
    if handler is not None:
        log.removeHandler(handler)
        handler.close()


if __name__ == "__main__":
    main()
