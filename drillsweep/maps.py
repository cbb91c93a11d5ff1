"""Reading a labelled map (``sweep.assemble`` builds it): its summary, its plane's dims
and its stationary boundary."""

import numpy as np
import xarray as xr

from .linear_stability import stability_boundary
from .outputs import LABEL_CODES
from .units import PLANE_AXES
from .validation import ParameterError


def summarize(stability_map: xr.Dataset) -> str:
    """A few lines on a saved map: model, grid, counts per label, boundary, provenance."""
    ds = stability_map
    lines = [f"{ds.attrs.get('title', 'map')}"]
    for dim in ds["label"].dims:
        values = ds[dim].values
        lines.append(
            f"  {dim}: {values.size} points from {values.min():g} to {values.max():g} "
            f"[{ds[dim].attrs.get('units', '')}]"
        )
    codes, counts = np.unique(ds["label"].values, return_counts=True)
    names = ds["label"].attrs.get("flag_meanings", "").split()
    total = int(counts.sum())
    lines.append(f"  labels ({total} cells):")
    for code, count in zip(codes, counts, strict=True):
        name = names[int(code)] if 0 <= int(code) < len(names) else f"code {int(code)}"
        lines.append(f"    {name:28s} {int(count):7d}  ({count / total:.1%})")
    if "determined" in ds:
        flags = ds["determined"].values
        flag_names = ds["determined"].attrs["flag_meanings"].split()
        lines.append(
            "  determined: "
            + ", ".join(
                f"{name} {int((flags == code).sum())}" for code, name in enumerate(flag_names)
            )
        )
    if "inferred" in ds:
        inferred = int(ds["inferred"].values.sum())
        lines.append(f"  inferred by refinement: {inferred} of {total} cells (not simulated)")
    two_d = ds["label"].ndim == 2 and min(ds["label"].shape) > 1
    curves = stationary_boundary(ds) if two_d else []
    if curves:
        points = np.concatenate(curves)
        column = plane_dims(ds)[1]
        lines.append(
            f"  stationary boundary: {len(curves)} curve(s), {column} from "
            f"{points[:, 0].min():.3g} to {points[:, 0].max():.3g}"
        )
    for key in ("drillsweep_version", "git_commit", "created", "compute_hosts", "fingerprint"):
        if key in ds.attrs:
            lines.append(f"  {key}: {ds.attrs[key]}")
    return "\n".join(lines)


# the planes of a map, (rows, columns): a 2-D slice over one of them is drawn with it
PLANES = tuple((rows[0], columns[0]) for rows, columns in PLANE_AXES.values())


def plane_dims(stability_map) -> tuple[str, str]:
    """(rows, columns) of a 2-D slice of a map: its plane's, or its label's two dims.

    A map with more dims is refused, naming them: select a slice first, e.g.
    ``ds.sel(crushing_angle=135)``.
    """
    dims = stability_map["label"].dims
    if len(dims) != 2:
        raise ParameterError(
            "stability_map",
            dims,
            "a 2-D slice of a map over two of its dims (select the others first, e.g. "
            "ds.isel(" + ", ".join(f"{d}=0" for d in dims[:-2]) + "))",
        )
    for rows, columns in PLANES:
        if set(dims) == {rows, columns}:
            return rows, columns
    return dims


def stationary_boundary(stability_map: xr.Dataset) -> list[np.ndarray]:
    """Boundary of the stationary region of a 2-D slice: a list of (k, 2) arrays of
    (column, row) coordinates, (ω0, ν) in the ω0–ν plane.

    The curves are the 0.5 contour of the indicator "label == stationary", so they run
    between the cell centres of stationary and non-stationary points.
    """
    dims = plane_dims(stability_map)
    indicator = (stability_map["label"] == LABEL_CODES["stationary"]).astype(float)
    return stability_boundary(indicator.to_dataset(name="stationary"), "stationary", 0.5, dims)
