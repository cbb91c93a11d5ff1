"""The sweep end to end: configuration → spec → runs (refined or not) → label check →
the map, written atomically; and ``sweep_map``, the same from Python."""

import dataclasses
from collections.abc import Callable

from omegaconf import DictConfig

from ..storage import write_dataset
from .assemble import build_map
from .check import check_labels
from .configure import sweep_spec
from .refinement import execute_refined
from .runner import SweepError, execute


def run(cfg: DictConfig, *, on_tile: Callable[[int], None] | None = None, spec=None):
    """Validate, compute (resuming from saved tiles), and write the map; return it.

    ``spec`` is ``sweep_spec(cfg)`` where the caller validated it already.
    """
    spec = spec or sweep_spec(cfg)
    if spec.refine:
        merged, summary, labels, simulated = execute_refined(spec, on_tile=on_tile)
        determined, reruns, stage = check_labels(spec, merged, labels, simulated)
        stability_map = build_map(spec, merged, determined, labels, simulated, stage)
    else:
        merged, summary = execute(spec, on_tile=on_tile)
        determined, reruns, stage = check_labels(spec, merged)
        stability_map = build_map(spec, merged, determined, stage=stage)
    summary = dataclasses.replace(summary, reruns=reruns)
    try:
        write_dataset(stability_map, spec.output_path)
    except OSError as error:
        raise SweepError(
            f"cannot write the map {spec.output_path}: {error}. All points are saved in "
            f"{spec.run_dir}; fix the cause and run the same command again (nothing is "
            "recomputed)"
        ) from error
    return stability_map, summary, spec


def sweep_map(*overrides: str, progress: bool = False):
    """Run a sweep from Python, with the command line's overrides; return its map.

    ``sweep_map("model=original", "grid=quick", "output.path=/tmp/m.nc")`` is
    ``python -m drillsweep`` with those overrides (saved tiles are resumed as there).
    """
    from ..config import compose_config

    stability_map, _, _ = run(compose_config(f"parallel.progress={progress}", *overrides))
    return stability_map
