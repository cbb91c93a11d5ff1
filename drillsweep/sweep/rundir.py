"""The run directory of a sweep: refused now if it cannot be written, its configuration
beside its tiles, and word of earlier run directories of the same output."""

import tempfile
import warnings
from pathlib import Path

from ..storage import NOT_PHYSICS, flatten
from ..validation import ParameterError
from .executors import connect
from .spec import SweepSpec


def _check_writable(field: str, directory: Path) -> None:
    """Raise a ParameterError now if files cannot be created in ``directory``."""
    try:
        directory.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=directory, prefix=".drillsweep-probe-"):
            pass
    except OSError as error:
        raise ParameterError(field, str(directory), f"a writable directory ({error})") from None


def _previous_configurations(spec: SweepSpec) -> list[str]:
    """Messages on earlier run directories of this output that used other settings."""
    import yaml

    mine = {
        k: v
        for k, v in flatten(yaml.safe_load(spec.config_yaml) or {}).items()
        if not k.startswith(NOT_PHYSICS)
    }
    messages = []
    for other in sorted(spec.run_root.glob(f"{spec.physics.law.model}-*/config.yaml")):
        if other.parent == spec.run_dir:
            continue
        theirs = flatten(yaml.safe_load(other.read_text()) or {})
        if theirs.get("output.path") != str(spec.output_path):
            continue
        theirs = {k: v for k, v in theirs.items() if not k.startswith(NOT_PHYSICS)}
        changed = [
            f"{key}: {theirs.get(key)!r} -> {mine.get(key)!r}"
            for key in sorted(set(mine) | set(theirs))
            if mine.get(key) != theirs.get(key)
        ]
        if changed:
            messages.append(
                f"{other.parent} holds tiles of {spec.output_path} computed with other "
                f"settings ({'; '.join(changed)}); they are not mixed into this run"
            )
        else:
            messages.append(
                f"{other.parent} holds tiles of {spec.output_path} with these settings "
                "but computed by another version of the numerics code; they are not "
                "mixed into this run"
            )
    return messages


def prepare_run_dir(spec: SweepSpec) -> None:
    """Refuse unwritable outputs and an unanswering Dask scheduler before any work, warn
    of earlier run directories of this output, and write the configuration beside the
    tiles."""
    _check_writable("output.run_dir", spec.run_dir)
    _check_writable("output.path", spec.output_path.parent)
    if spec.backend == "dask" and spec.address:
        connect(spec.address).close()  # refused now, before any work, if nothing answers
    for message in _previous_configurations(spec):
        warnings.warn(message, stacklevel=3)  # at the caller of ``runner.execute``
    (spec.run_dir / "config.yaml").write_text(spec.config_yaml)
