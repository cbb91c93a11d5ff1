"""``python -m drillsweep.cli.plot OUT MAP.nc [MAP.nc ...]``: Fig. 5 from saved maps."""

import argparse
from pathlib import Path

from ..plots import plot_fig5
from ..storage import open_map


def main(argv=None) -> None:
    """Draw Fig. 5 (a .png and a .pdf) from maps written by ``python -m drillsweep``."""
    parser = argparse.ArgumentParser(description=main.__doc__)
    parser.add_argument("output", help="figure path (a .png and a .pdf are written)")
    parser.add_argument("maps", nargs="+", help="NetCDF maps written by python -m drillsweep")
    args = parser.parse_args(argv)
    maps = {}
    for path in args.maps:
        stability_map = open_map(path)
        maps[stability_map.attrs.get("model", Path(path).stem)] = stability_map
    plot_fig5(maps, args.output)
    print(f"figure written to {Path(args.output).with_suffix('.png')} and .pdf")


if __name__ == "__main__":
    main()
