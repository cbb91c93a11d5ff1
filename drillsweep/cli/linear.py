"""``python -m drillsweep.cli.linear``: the linear-stability map of the original model."""

import argparse
import time
from pathlib import Path

import numpy as np

from ..linear_stability import ascii_map, linear_stability_map
from ..plots import plot_linear_stability, save_figure
from ..storage import write_dataset
from ..validation import check_integer


def main(argv=None) -> None:
    """Compute and save the linear-stability map of the original model."""
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("--n", type=int, default=200, help="grid points per axis")
    parser.add_argument("--omega0", type=float, nargs=2, default=(0.5, 12.0))
    parser.add_argument("--nu", type=float, nargs=2, default=(0.05, 2.5))
    parser.add_argument("--output", default="results/linear_stability_original.nc")
    args = parser.parse_args(argv)
    check_integer("--n", args.n, lower=2)
    start = time.perf_counter()
    result = linear_stability_map(np.linspace(*args.omega0, args.n), np.linspace(*args.nu, args.n))
    elapsed = time.perf_counter() - start
    result.attrs["wall_time_s"] = elapsed
    write_dataset(result, args.output)
    figure = str(Path(args.output).with_suffix(".png"))
    save_figure(plot_linear_stability(result), figure)
    print(ascii_map(result))
    print(
        f"{args.n}x{args.n} points in {elapsed:.1f} s; "
        f"stable share {float(result.stable.mean()):.1%}; written to {args.output} and {figure}"
    )


if __name__ == "__main__":
    main()
