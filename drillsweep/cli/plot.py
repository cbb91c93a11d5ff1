"""``drillsweep plot OUT MAP.nc [MAP.nc ...]``: Fig. 5 from saved maps, one per model
and plane; maps of the driller's plane (``grid=wob_rpm``) make a second row."""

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
    planes = {"omega0_nu": {}, "wob_rpm": {}}
    sources = {}
    for path in args.maps:
        try:
            stability_map = open_map(path)
        except (OSError, ValueError) as error:
            reason = " ".join(str(error).split())
            raise ParameterError("map", path, f"a readable NetCDF map ({reason})") from None
        model = stability_map.attrs.get("model", Path(path).stem)
        plane = stability_map.attrs.get("plane", "omega0_nu")
        if stability_map["label"].ndim != 2:
            raise ParameterError("map", path, "a map of one plane (this one has more dims)")
        if (plane, model) in sources:
            raise ParameterError(
                "map",
                path,
                f"one map per model and plane ({sources[plane, model]} is the {model} "
                f"map of the {plane} plane already)",
            )
        planes[plane][model], sources[plane, model] = stability_map, path
    if not planes["omega0_nu"]:
        raise ParameterError("maps", args.maps, "at least one map of the ω0–ν plane")
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    plot_fig5(planes["omega0_nu"], args.output, planes["wob_rpm"] or None)
    print(f"figure written to {Path(args.output).with_suffix('.png')} and .pdf")


if __name__ == "__main__":
    main()
