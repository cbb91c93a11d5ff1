"""``drillsweep plot OUT MAP.nc [MAP.nc ...]``: Fig. 5 from saved maps, one per model."""

import argparse
from pathlib import Path

from ..plots import plot_fig5
from ..storage import open_map
from ..validation import ParameterError


def main(argv=None) -> None:
    """Draw Fig. 5 (a .png and a .pdf) from maps written by ``drillsweep``."""
    parser = argparse.ArgumentParser(prog="drillsweep plot", description=main.__doc__)
    parser.add_argument("output", help="figure path (a .png and a .pdf are written)")
    parser.add_argument("maps", nargs="+", help="NetCDF maps written by drillsweep")
    args = parser.parse_args(argv)
    maps, sources = {}, {}
    for path in args.maps:
        try:
            stability_map = open_map(path)
        except (OSError, ValueError) as error:
            raise ParameterError("map", path, f"a readable NetCDF map ({error})") from None
        model = stability_map.attrs.get("model", Path(path).stem)
        if model in maps:
            raise ParameterError(
                "map", path, f"one map per model ({sources[model]} is the {model} map already)"
            )
        maps[model], sources[model] = stability_map, path
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    plot_fig5(maps, args.output)
    print(f"figure written to {Path(args.output).with_suffix('.png')} and .pdf")


if __name__ == "__main__":
    main()
