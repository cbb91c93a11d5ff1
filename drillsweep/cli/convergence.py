"""``drillsweep convergence``: maps at dt, dt/2, ... and how far their answers move.

Sweeps each model's map on a grid of ``--n`` × ``--n`` points of the default plane at the
configured step and at ``--halvings`` successive halvings of it, and once more at the
configured step with the kick perturbed as the label check perturbs it (maps and tiles
under ``--maps``, resumed as any sweep), then writes the comparison per band of the plane
(``drillsweep/convergence.py``) to ``--output`` and prints it.
"""

import argparse
from pathlib import Path

from ..convergence import chip_resolved_errors, compare, write_report
from ..validation import check_integer, check_real


def parser() -> argparse.ArgumentParser:
    """The command line's arguments; the step and the tolerances default to the
    configuration's (``solver.dt``, ``check.amplitude_tolerance``, ``check.fraction_tolerance``)."""
    parser = argparse.ArgumentParser(prog="drillsweep convergence", description=__doc__)
    parser.add_argument("--models", nargs="+", default=["original", "improved"])
    parser.add_argument("--n", type=int, default=60, help="grid points per axis")
    parser.add_argument("--halvings", type=int, default=3, help="dt/2, ..., dt/2**halvings")
    parser.add_argument("--dt", type=float, help="the step compared [s] (default: solver.dt)")
    parser.add_argument(
        "--rel", type=float, help="amplitude tolerance (default: check.amplitude_tolerance)"
    )
    parser.add_argument(
        "--fractions", type=float, help="fraction tolerance (default: check.fraction_tolerance)"
    )
    parser.add_argument("--maps", default="results/sweep/convergence")
    parser.add_argument("--output", default="results/convergence.json")
    parser.add_argument("--figure", default="docs/figures/convergence", help="without suffix")
    parser.add_argument(
        "--statistics",
        action="store_true",
        help="compare maps with the stick band's stage at dt and dt/2 instead (their long "
        "runs at dt to dt/4), written to --output",
    )
    parser.add_argument("overrides", nargs="*", help="further sweep overrides (key=value)")
    return parser


def main(argv=None) -> None:
    from ..config import compose_config
    from ..sweep import sweep_map

    args = parser().parse_args(argv)
    check_integer("--n", args.n, lower=2)
    check_integer("--halvings", args.halvings, lower=1, upper=6)
    # every model's configuration, composed before any sweep (a bad override is refused
    # at once); the step and the tolerances not given are the configured ones
    configs = {model: compose_config(f"model={model}", *args.overrides) for model in args.models}
    first = configs[args.models[0]]
    args.dt = first.solver.dt if args.dt is None else args.dt
    args.rel = first.check.amplitude_tolerance if args.rel is None else args.rel
    args.fractions = first.check.fraction_tolerance if args.fractions is None else args.fractions
    check_real("--dt", args.dt, lower=0.0, lower_open=True, unit="s")
    check_real("--rel", args.rel, lower=0.0, lower_open=True)
    check_real("--fractions", args.fractions, lower=0.0, lower_open=True)
    maps_dir = Path(args.maps)
    if args.statistics:
        return statistics_main(args, maps_dir)
    reports = []
    for model in args.models:
        maps = []
        for k in range(args.halvings + 1):
            dt = args.dt / 2**k
            print(f"{model}: sweeping at dt = {dt * 1e3:g} ms", flush=True)
            # the first map says which of its labels the numerics decide
            check_labels = f"check.labels={'all' if k == 0 else 'off'}"
            maps.append(_sweep(args, maps_dir, model, dt, f"{model}_dt{k}", check_labels))
        # the first map with its kick perturbed as the label check perturbs it: which
        # cells' metrics the model itself determines
        check = configs[model].check
        kick = float(maps[0].attrs["solver_kick"]) * (1.0 + float(check.kick_perturbation))
        print(f"{model}: sweeping at dt = {args.dt * 1e3:g} ms with the kick {kick!r}", flush=True)
        perturbed = sweep_map(
            f"model={model}",
            f"grid.n_omega0={args.n}",
            f"grid.n_nu={args.n}",
            f"solver.dt={args.dt!r}",
            *args.overrides,
            f"solver.kick={kick!r}",
            f"output.path={maps_dir / f'{model}_dt0_kicked.nc'}",
            f"output.run_dir={maps_dir / 'runs'}",
            "check.labels=off",
            progress=True,
        )
        report = compare(
            maps, model, rel=args.rel, fraction_tol=args.fractions, perturbed=perturbed
        )
        if model == "improved" and not args.overrides:
            print("improved: the default step against its chips resolved", flush=True)
            report.chip_resolved = chip_resolved_errors(args.dt)
        print(report, flush=True)
        reports.append(report)
    from ..plots import plot_convergence

    written = write_report(reports, args.output)
    plot_convergence([r.as_dict() for r in reports], args.figure)
    print(f"written to {written} and {args.figure}.png")


def _sweep(args, maps_dir: Path, model: str, dt: float, name: str, *settings: str):
    """One map of the study: ``model`` at step ``dt`` on the n × n grid, into
    ``maps_dir/name.nc``, with the further ``settings`` and the command line's overrides."""
    from ..sweep import sweep_map

    return sweep_map(
        f"model={model}",
        f"grid.n_omega0={args.n}",
        f"grid.n_nu={args.n}",
        f"solver.dt={dt!r}",
        f"output.path={maps_dir / f'{name}.nc'}",
        f"output.run_dir={maps_dir / 'runs'}",
        *settings,
        *args.overrides,
        progress=True,
    )


def statistics_main(args, maps_dir: Path) -> None:
    """``--statistics``: each model's map with the stage at dt and at dt/2, compared per
    band (``convergence.compare_statistics``), into ``--output`` as JSON."""
    import json

    from ..convergence import compare_statistics

    out = {}
    for model in args.models:
        maps = []
        for k in range(2):
            dt = args.dt / 2**k
            print(f"{model}: sweeping with the stick band's stage at dt = {dt * 1e3:g} ms")
            name = f"{model}_statistics_dt{k}"
            stage = ("check.labels=all", "statistics.enabled=true")
            maps.append(_sweep(args, maps_dir, model, dt, name, *stage))
        out[model] = {
            "steps_s": [args.dt, args.dt / 2, args.dt / 4],
            "bands": compare_statistics(*maps),
            "compute_hosts": maps[0].attrs.get("compute_hosts"),
        }
        print(json.dumps(out[model], indent=1), flush=True)
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    Path(args.output).write_text(json.dumps(out, indent=2))
    print(f"written to {args.output}")


if __name__ == "__main__":
    main()
