"""``drillsweep`` (and ``python -m drillsweep``): the sweep, and the commands beside it.

drillsweep [OVERRIDES ...]        a sweep configured by Hydra (cli/sweep.py)
drillsweep summary MAP.nc         model, grid, counts per label, boundary, provenance
drillsweep plot OUT MAP.nc ...    Fig. 5 from saved maps (one per model)
drillsweep presets                the options of every config group
drillsweep compile [MODEL ...]    the default kernels, compiled side by side (make sweep)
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
    from ..config import CONFIG_DIR, presets

    for group in sorted(p.name for p in CONFIG_DIR.iterdir() if p.is_dir()):
        prefix = "+" if group == "experiment" else ""
        print(f"{prefix}{group}: {', '.join(presets(group))}")


def _plot(argv) -> None:
    from .plot import main as plot_main

    plot_main(argv)


def _linear(argv) -> None:
    from .linear import main as linear_main

    linear_main(argv)


def _convergence(argv) -> None:
    from .convergence import main as convergence_main

    convergence_main(argv)


def _compile_one(model: str) -> tuple[str, bool]:
    from ..laws import make_law
    from ..solver import Simulator

    return model, Simulator(law=make_law(model)).compile()


def _compile(argv) -> None:
    import argparse
    import os
    from concurrent.futures import ProcessPoolExecutor

    parser = argparse.ArgumentParser(
        prog="drillsweep compile",
        description="compile (or load from numba's cache) the default kernel of each model, "
        "one process per model, side by side",
    )
    parser.add_argument("models", nargs="*", default=["original", "improved"])
    args = parser.parse_args(argv)
    workers = max(1, min(len(args.models), os.cpu_count() or 1))
    with ProcessPoolExecutor(max_workers=workers) as pool:
        for model, compiled in pool.map(_compile_one, args.models):
            print(f"{model}: kernel {'compiled' if compiled else 'loaded from the cache'}")


COMMANDS = {
    "summary": _summary,
    "compile": _compile,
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


# Hydra's flags after which it does not compose and run the configuration as given:
# help, shell completion, another config directory or file, a rerun of a pickled job
_HYDRA_OWN = (
    "help",
    "hydra_help",
    "info",
    "shell_completion",
    "config_path",
    "config_name",
    "config_dir",
    "experimental_rerun",
)
# a multirun of up to this many jobs has each composed first (about 0.2 s each); of a
# larger one, this many jobs that take the values of every swept key in turn
MAX_CHECKED_JOBS = 32


def _check_composition(argv) -> None:
    """Compose the configuration of every job first, so that a misspelt key, an unknown
    preset or a value of the wrong type is one line and exit status 2, as any other bad
    input (Hydra's own report is several lines and status 1), before anything runs."""
    from ..config import compose_configs

    try:
        jobs = _jobs(argv)
        if jobs:
            compose_configs(jobs)
    except ParameterError as error:
        print(f"drillsweep: invalid configuration: {error}", file=sys.stderr)
        sys.exit(2)


def _jobs(argv) -> list[list[str]] | None:
    """The overrides of each job the command line runs (one, or a multirun's), or None
    where Hydra is to read the command line itself (its help, another config, a sweep
    over a glob of presets)."""
    import contextlib
    import io

    from hydra._internal.utils import get_args_parser

    try:
        with contextlib.redirect_stderr(io.StringIO()):  # Hydra reports a bad flag itself
            args = get_args_parser().parse_args(argv)
    except SystemExit:
        return None
    if any(getattr(args, name, None) for name in _HYDRA_OWN):
        return None
    if not args.multirun:
        return [args.overrides]
    if any("glob(" in override for override in args.overrides):
        return None  # expanded by Hydra's config loader
    return _multirun_jobs(args.overrides)


def _multirun_jobs(overrides: list[str]) -> list[list[str]]:
    """The jobs of a multirun (Hydra's basic sweeper), or where they are more than
    ``MAX_CHECKED_JOBS``, as many jobs that take the values of every swept key in turn
    (the others at their first value)."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    from ..config import configuration_error

    try:
        parsed = OverridesParser.create().parse_overrides(overrides)
        jobs = BasicSweeper.split_arguments(parsed, None)[0]
    except HydraException as error:
        raise configuration_error(error) from error
    if len(jobs) <= MAX_CHECKED_JOBS:
        return jobs
    choices = []  # the values of each override, as the basic sweeper writes them
    for override in parsed:
        key = override.get_key_element()
        if override.is_sweep_override():
            choices.append([f"{key}={value}" for value in override.sweep_string_iterator()])
        else:
            choices.append([f"{key}={override.get_value_element_as_str()}"])
    first = [values[0] for values in choices]
    varied = [first]  # the second value of each swept key, then the third, ...
    for n in range(1, max(len(values) for values in choices)):
        varied += [
            [*first[:k], values[n], *first[k + 1 :]]
            for k, values in enumerate(choices)
            if n < len(values)
        ]
    return varied[:MAX_CHECKED_JOBS]


if __name__ == "__main__":
    main()
