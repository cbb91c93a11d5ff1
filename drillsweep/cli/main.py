"""``drillsweep`` (and ``python -m drillsweep``): the sweep, and the commands beside it.

drillsweep [OVERRIDES ...]        a sweep configured by Hydra (cli/sweep.py)
drillsweep summary MAP.nc         model, grid, counts per label, boundary, provenance
drillsweep plot OUT MAP.nc ...    Fig. 5 from saved maps (one per model)
drillsweep presets                the options of every config group
drillsweep linear [...]           the linear-stability map (cli/linear.py)
drillsweep convergence [...]      maps at dt, dt/2, ... compared per band (cli/convergence.py)
drillsweep --version              drillsweep's version, and numba's
"""

import sys

from .._version import __version__
from ..validation import ParameterError


def _version(argv) -> None:
    import numba

    print(f"drillsweep {__version__} (numba {numba.__version__})")


def _summary(argv) -> None:
    import argparse

    from ..maps import summarize
    from ..storage import open_map

    parser = argparse.ArgumentParser(prog="drillsweep summary", description="summarise maps")
    parser.add_argument("maps", nargs="+", help="NetCDF maps written by drillsweep")
    args = parser.parse_args(argv)
    for path in args.maps:
        try:
            stability_map = open_map(path)
        except (OSError, ValueError) as error:
            reason = " ".join(str(error).split())  # one line, whatever the reader said
            raise ParameterError("map", path, f"a readable NetCDF map ({reason})") from None
        print(f"{path}:")
        print(summarize(stability_map))


def _presets(argv) -> None:
    from ..config import CONFIG_DIR

    for group in sorted(p for p in CONFIG_DIR.iterdir() if p.is_dir()):
        options = sorted(f.stem for f in group.glob("*.yaml"))
        prefix = "+" if group.name == "experiment" else ""
        print(f"{prefix}{group.name}: {', '.join(options)}")


def _plot(argv) -> None:
    from .plot import main as plot_main

    plot_main(argv)


def _linear(argv) -> None:
    from .linear import main as linear_main

    linear_main(argv)


def _convergence(argv) -> None:
    from .convergence import main as convergence_main

    convergence_main(argv)


COMMANDS = {
    "summary": _summary,
    "plot": _plot,
    "presets": _presets,
    "linear": _linear,
    "convergence": _convergence,
    "--version": _version,
    "-V": _version,
}


def main(argv=None) -> None:
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] in COMMANDS:
        try:
            COMMANDS[argv[0]](argv[1:])
        except ParameterError as error:
            print(f"drillsweep: invalid input: {error}", file=sys.stderr)
            sys.exit(2)
        return
    _check_composition(argv)
    from .sweep import main as sweep_main

    sys.argv = [sys.argv[0], *argv]
    sweep_main()


def _check_composition(argv) -> None:
    """Compose the overrides of a single run first, so that a misspelt key, an unknown
    preset or a value of the wrong type is one line and exit status 2, as any other bad
    input (Hydra's own report is several lines and status 1). Runs with Hydra's flags or
    ``hydra.*`` overrides, and multiruns, are left to Hydra."""
    if any(arg.startswith(("-", "hydra.", "+hydra")) for arg in argv):
        return
    from hydra.errors import HydraException

    from ..config import compose_config

    try:
        compose_config(*argv)
    except HydraException as error:
        unknown = _unknown_preset(str(error))
        if unknown is not None:
            print(f"drillsweep: invalid configuration: {unknown}", file=sys.stderr)
            sys.exit(2)
        message = str(error).split("Config search path")[0]
        if error.__cause__ is not None:  # the reason, e.g. the value's type
            message += f": {str(error.__cause__).splitlines()[0]}"
        message = " ".join(message.split())
        print(f"drillsweep: invalid configuration: {message}", file=sys.stderr)
        sys.exit(2)


def _unknown_preset(message: str) -> str | None:
    """Hydra's "Could not find 'GROUP/OPTION'" as the one line every bad input gets,
    naming the presets of the group (not the internal ``*_schema`` options)."""
    import re

    from ..config import CONFIG_DIR

    found = re.search(r"Could not find '([\w+]+)/([^']*)'", message)
    if found is None:
        return None
    group, option = found.groups()
    presets = sorted(f.stem for f in (CONFIG_DIR / group.lstrip("+")).glob("*.yaml"))
    if not presets:
        return None
    return str(ParameterError(group, option, f"a preset: {', '.join(presets)}"))


if __name__ == "__main__":
    main()
