"""Figures of the maps: label maps of any 2-D slice, Fig. 5, the linear-stability map.

Colours and names of the labels come from the one table of outputs (``outputs.py``).
"""

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import xarray as xr
from matplotlib.colors import TwoSlopeNorm

from .outputs import LABEL_COLOURS, LABEL_NAMES
from .validation import ParameterError


def plot_linear_stability(stability_map: xr.Dataset, ax=None):
    """Growth rate of the rightmost root over the plane, with the stability boundary."""
    if ax is None:
        _, ax = plt.subplots(figsize=(7, 4.5), constrained_layout=True)
    rate = stability_map["growth_rate"]
    limit = float(np.nanmax(np.abs(rate)))
    mesh = ax.pcolormesh(
        stability_map["omega0"],
        stability_map["nu"],
        rate,
        cmap="RdBu_r",
        norm=TwoSlopeNorm(0.0, -limit, limit),
        shading="nearest",
    )
    ax.contour(stability_map["omega0"], stability_map["nu"], rate, levels=[0.0], colors="k")
    ax.figure.colorbar(mesh, ax=ax, label="growth rate of the rightmost root [1/s]")
    ax.set_xlabel("ω0 = Ω0/ω_t [1]")
    ax.set_ylabel("ν = V0/v_ref [1]")
    model = stability_map.attrs.get("model", "original")
    ax.set_title(f"Linear stability of stationary drilling ({model} model); black: boundary")
    return ax


def save_figure(ax, path) -> None:
    """Save the figure of ``ax`` to ``path`` and close it."""
    ax.figure.savefig(path, dpi=130)
    plt.close(ax.figure)


def as_label_map(stability_map) -> tuple[xr.Dataset, tuple[str, str]]:
    """A 2-D slice of a map with a ``label``, its dims (rows, columns) first, and those
    dims; a clear error otherwise (``maps.plane_dims``).

    Takes a map Dataset (in any order of its dims) or its ``label`` DataArray.
    """
    from .maps import plane_dims

    if isinstance(stability_map, xr.DataArray):
        stability_map = stability_map.to_dataset(name=stability_map.name or "label")
    if not isinstance(stability_map, xr.Dataset) or "label" not in stability_map:
        raise ParameterError(
            "stability_map", type(stability_map).__name__, "a drillsweep map (a Dataset with label)"
        )
    dims = plane_dims(stability_map)
    return stability_map.transpose(*dims, ...), dims


def axis_label(coordinate: xr.DataArray) -> str:
    """``long name [units]`` of a map's coordinate."""
    name = coordinate.attrs.get("long_name", coordinate.name)
    return f"{name} [{coordinate.attrs.get('units', '1')}]"


UNDETERMINED_HATCH = "xxxx"  # over the cells whose label the numerics do not decide (checks.py)
INFERRED_HATCH = "...."  # over the cells adaptive refinement labelled without a run (refine.py)


def _flagged(stability_map: xr.Dataset, dims) -> list:
    """The flagged cells over ``dims``, as (mask, hatch, legend entry), for each flag some
    cell carries: undetermined (the ``determined`` variable) and inferred (``inferred``,
    a refined map's, with the label check on or off)."""
    from .checks import UNDETERMINED

    flags = []
    if "determined" in stability_map:
        mask = stability_map["determined"].transpose(*dims).values == UNDETERMINED
        flags.append((mask, UNDETERMINED_HATCH, "label undetermined"))
    if "inferred" in stability_map:
        mask = stability_map["inferred"].transpose(*dims).values == 1
        flags.append((mask, INFERRED_HATCH, "label inferred, not simulated"))
    return [flag for flag in flags if flag[0].any()]


def _cell_edges(centres: np.ndarray) -> np.ndarray:
    """Edges of the cells around sorted centres (half way between neighbours)."""
    if centres.size == 1:
        return np.array([centres[0] - 0.5, centres[0] + 0.5])
    middle = 0.5 * (centres[1:] + centres[:-1])
    return np.concatenate([[2 * centres[0] - middle[0]], middle, [2 * centres[-1] - middle[-1]]])


def _hatch_cells(ax, columns: np.ndarray, rows: np.ndarray, mask: np.ndarray, hatch) -> None:
    """Hatch the cells of ``mask`` (rows, columns) with ``hatch``, each as its own rectangle."""
    from matplotlib.collections import PatchCollection
    from matplotlib.patches import Rectangle

    x, y = _cell_edges(columns), _cell_edges(rows)
    cells = [
        Rectangle((x[j], y[i]), x[j + 1] - x[j], y[i + 1] - y[i]) for i, j in np.argwhere(mask)
    ]
    ax.add_collection(
        PatchCollection(cells, facecolor="none", edgecolor="k", linewidth=0.0, hatch=hatch)
    )


def plot_map(
    stability_map,
    ax=None,
    *,
    title: str | None = None,
    legend=True,
    variable: str | None = None,
    cmap="viridis",
    limits: tuple[float, float] | None = None,
):
    """Label map of a sweep: one colour and legend entry per label, stationary boundary.

    ``stability_map`` is a map (``xarray.open_dataset`` of a drillsweep map) or its
    ``label``, over two dims: its plane (ω0–ν or weight on bit–rpm), or any 2-D slice of
    a map with more dims (``ds.sel(crushing_angle=135)``, ``ds.isel(nu=10)``); the axes
    are labelled with the coordinates' long names and units. The legend stands outside
    the axes, right of the map. Cells whose label the numerics do not decide (the map's
    ``determined`` flag) are cross-hatched, and those adaptive refinement labelled
    without a run (``grid.refine``) dotted.

    ``variable``: draw that variable of the map instead of the labels, in ``cmap`` over
    ``limits`` (its range where None), with a colour bar of its long name and units; for
    example ``variable="stick_batch_share"``, the share of 20 s batches with a stick of
    a map with the stick band's stage, or ``"stick_slip_severity"``.
    """
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch

    from .maps import stationary_boundary

    stability_map, (rows, columns) = as_label_map(stability_map)
    if ax is None:
        _, ax = plt.subplots(figsize=(8.2, 4.5), constrained_layout=True)
    if variable is None:
        colours = ListedColormap([LABEL_COLOURS[name] for name in LABEL_NAMES])
        norm = BoundaryNorm(np.arange(len(LABEL_NAMES) + 1) - 0.5, colours.N)
        values, options = stability_map["label"].values, {"cmap": colours, "norm": norm}
    else:
        if variable not in stability_map:
            raise ParameterError("variable", variable, "a variable of the map")
        values = stability_map[variable].transpose(rows, columns).values
        vmin, vmax = limits if limits else (None, None)
        options = {"cmap": cmap, "vmin": vmin, "vmax": vmax}
    mesh = ax.pcolormesh(
        stability_map[columns], stability_map[rows], values, shading="nearest", **options
    )
    if variable is not None:
        bar = ax.figure.colorbar(mesh, ax=ax, shrink=0.85)
        bar.set_label(axis_label(stability_map[variable]), fontsize=7)
    flagged = _flagged(stability_map, (rows, columns))
    two_d = min(stability_map.sizes[rows], stability_map.sizes[columns]) > 1
    for mask, hatch, _ in flagged:
        _hatch_cells(ax, stability_map[columns].values, stability_map[rows].values, mask, hatch)
    if two_d:
        for curve in stationary_boundary(stability_map):
            ax.plot(curve[:, 0], curve[:, 1], color="k", lw=1.5)
    if legend and variable is None:
        present = np.unique(stability_map["label"].values)
        handles = [
            Patch(color=LABEL_COLOURS[LABEL_NAMES[c]], label=LABEL_NAMES[c].replace("_", " "))
            for c in present
        ]
        for _, hatch, name in flagged:
            handles.append(Patch(facecolor="white", hatch=hatch, label=name))
        handles.append(plt.Line2D([], [], color="k", lw=1.5, label="stationary boundary"))
        ax.legend(
            handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7,
            frameon=False,
        )  # fmt: skip
    ax.set_xlabel(axis_label(stability_map[columns]))
    ax.set_ylabel(axis_label(stability_map[rows]))
    ax.set_title(title or f"{stability_map.attrs.get('model', '')} model")
    return ax


def plot_fig5(maps: dict, path=None, driller_maps: dict | None = None):
    """Fig. 5: one label panel per model plus the stationary boundaries on one plane.

    ``maps`` maps model names to Datasets; each model's linear stability boundary is
    drawn where its map carries ``linear_growth_rate``. ``driller_maps`` (model names to
    maps of the weight-on-bit × rpm plane) adds a second row of the same panels, and,
    where they carry it, a third of their stick-slip severity (``stick_slip_severity``).
    """
    rows = [maps] + ([driller_maps] if driller_maps else [])
    severity = bool(driller_maps) and all("stick_slip_severity" in m for m in driller_maps.values())
    columns = max(len(row) for row in rows) + 1
    fig, axes = plt.subplots(
        len(rows) + severity,
        columns,
        figsize=(5.2 * columns, 4.4 * (len(rows) + severity)),
        constrained_layout=True,
        squeeze=False,
    )
    for ax_row, row in zip(axes, rows, strict=False):
        _plane_row(ax_row, row)
    if severity:
        for ax in axes[-1][len(driller_maps) :]:
            ax.set_visible(False)
        for ax, (model, stability_map) in zip(axes[-1], driller_maps.items(), strict=False):
            plot_map(
                stability_map, ax, variable="stick_slip_severity", cmap="cividis",
                limits=(0.0, 2.0),  # above 1 the bit stops: the stick band's 2-15 saturate
                title=f"{model}: stick-slip severity (window)",
            )  # fmt: skip
    if path is not None:
        fig.savefig(Path(path).with_suffix(".png"), dpi=130, metadata={"Software": None})
        fig.savefig(
            Path(path).with_suffix(".pdf"), metadata={"CreationDate": None, "Producer": None}
        )
        plt.close(fig)
    return fig


def _plane_row(axes, maps: dict) -> None:
    """Label panels of the maps of one plane, and their boundaries overlaid in the last."""
    from .linear_stability import stability_boundary
    from .maps import plane_dims, stationary_boundary

    styles = {"original": "tab:blue", "improved": "tab:red"}
    overlay = axes[-1]
    for ax in axes[len(maps) : -1]:
        ax.set_visible(False)
    for ax, (model, stability_map) in zip(axes, maps.items(), strict=False):
        plot_map(stability_map, ax, title=f"{model} model")
        colour = styles.get(model, "k")
        dims = plane_dims(stability_map)
        for k, curve in enumerate(stationary_boundary(stability_map)):
            overlay.plot(
                curve[:, 0],
                curve[:, 1],
                color=colour,
                label=f"{model}: stationary boundary" if k == 0 else None,
            )
        if "linear_growth_rate" in stability_map:
            linear = stability_boundary(stability_map, "linear_growth_rate", 0.0, dims)
            for k, curve in enumerate(linear):
                overlay.plot(
                    curve[:, 0],
                    curve[:, 1],
                    color=colour,
                    ls="--",
                    label=f"{model}: linear stability boundary" if k == 0 else None,
                )
    first = next(iter(maps.values()))
    rows, columns = plane_dims(first)
    overlay.set_xlim(float(first[columns].min()), float(first[columns].max()))
    overlay.set_ylim(float(first[rows].min()), float(first[rows].max()))
    overlay.set_xlabel(axis_label(first[columns]))
    overlay.set_ylabel(axis_label(first[rows]))
    overlay.set_title("boundaries of the stationary regions")
    overlay.legend(fontsize=7, loc="upper right")


def plot_convergence(reports: list[dict], path=None):
    """Per model and band: the share of non-stationary cells within tolerance of the
    finest step (dashed: of those whose metrics the model determines, where the report
    says), and the share of cells whose label changes, against the step.

    ``reports`` are ``ConvergenceReport.as_dict()`` values (``results/convergence.json``).
    """
    fig, axes = plt.subplots(
        2, len(reports), figsize=(4.6 * len(reports), 6.0), squeeze=False, constrained_layout=True
    )
    for column, report in enumerate(reports):
        steps_ms = np.array(report["steps_s"]) * 1e3
        top, bottom = axes[0, column], axes[1, column]
        for name, band in report["bands"].items():
            shares = [np.nan if s is None else 100 * s for s in band["within_tolerance_of_finest"]]
            (line,) = top.semilogx(steps_ms[:-1], shares, "o-", label=name)
            if band.get("within_tolerance_of_finest_where_determined") is not None:
                determined = [
                    np.nan if s is None else 100 * s
                    for s in band["within_tolerance_of_finest_where_determined"]
                ]
                top.semilogx(
                    steps_ms[:-1], determined, "s--", color=line.get_color(), markersize=4,
                    label=f"{name}, metrics determined",
                )  # fmt: skip
            bottom.semilogx(
                steps_ms[:-1], 100 * np.array(band["label_change_per_halving"]), "o-", label=name
            )
        for ax in (top, bottom):
            ax.set_xticks(steps_ms[:-1], [f"{s:g}" for s in steps_ms[:-1]])
            ax.minorticks_off()
        top.set_title(f"{report['model']} model")
        top.set_ylabel("non-stationary cells within\ntolerance of the finest step [%]")
        top.set_ylim(0, 102)
        bottom.set_ylabel("cells whose label changes\nwhen the step is halved [%]")
        bottom.set_xlabel("time step dt [ms]")
        top.legend(fontsize=7)
    if path is not None:
        for suffix in (".png", ".pdf"):
            fig.savefig(f"{path}{suffix}", dpi=130)
        plt.close(fig)
    return fig


# the stick band's panels: (variable, colour map, limits or None)
STICK_BAND_PANELS = (
    ("lyapunov_exponent", "magma", None),
    ("long_run_stick_fraction", "viridis", (0.0, 1.0)),
    ("stick_batch_share", "viridis", (0.0, 1.0)),
    ("long_run_stick_slip_severity", "cividis", None),
    ("stationary_share", "RdBu", (0.0, 1.0)),
)


def plot_stick_band(maps: dict, path=None, omega0_max: float = 2.2):
    """The stick band of maps with the stage (``statistics.enabled``): one row per model,
    one ``plot_map`` panel per variable of ``STICK_BAND_PANELS`` over ω0 <=
    ``omega0_max``, undetermined cells cross-hatched."""
    fig, axes = plt.subplots(
        len(maps),
        len(STICK_BAND_PANELS),
        figsize=(3.9 * len(STICK_BAND_PANELS), 3.3 * len(maps)),
        constrained_layout=True,
        squeeze=False,
    )
    for ax_row, (model, ds) in zip(axes, maps.items(), strict=True):
        band = ds.sel(omega0=ds.omega0[ds.omega0 <= omega0_max])
        for ax, (name, cmap, limits) in zip(ax_row, STICK_BAND_PANELS, strict=True):
            plot_map(band, ax, title=model, variable=name, cmap=cmap, limits=limits)
    if path is not None:
        fig.savefig(Path(path).with_suffix(".png"), dpi=110, metadata={"Software": None})
        plt.close(fig)
    return fig
