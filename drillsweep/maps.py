"""The labelled map of a sweep: one ``xarray.Dataset`` over dims ``(nu, omega0)``.

Variables carry ``units`` and ``long_name``; the label follows CF with integer codes,
``flag_values`` and ``flag_meanings``; the attributes hold the provenance (resolved
configuration as YAML, package version, git commit, solver settings, creation time,
and the processors and compilers that computed its tiles).
"""

import dataclasses
import datetime
import subprocess
from pathlib import Path

import numpy as np
import xarray as xr

from ._version import __version__
from .labels import cf_attributes, classify_many
from .linear_stability import growth_rates, linear_stability_map, stability_boundary
from .outputs import HALF_RANGES, LABEL_CODES, METRIC_INDEX, METRICS, RENAMED, STATUS_NAMES
from .plane import to_dimensional
from .units import PLANE_AXES
from .validation import ParameterError


def _git_commit() -> str:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
            cwd=Path(__file__).resolve().parent,
        )
        return out.stdout.strip() if out.returncode == 0 else "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def _metric(metrics: np.ndarray, name: str, shape) -> np.ndarray:
    return metrics[:, METRIC_INDEX[name]].reshape(shape)


def label_points(spec, merged: dict) -> np.ndarray:
    """Label codes of the flattened grid from the stored statuses and metrics.

    Each slice of the sweep is labelled with its own solver's tolerances.
    """
    labels = np.empty(spec.n_points, dtype=np.int8)
    for index, physics in enumerate(spec.slices):
        part = spec.slice_part(index)
        solver = physics.solver
        labels[part] = classify_many(
            merged["statuses"][part],
            merged["metrics"][part],
            solver.stationary_tolerance,
            solver.bounce_tolerance,
            solver.decay_rate,
            solver.decay_ceiling,
        )
    return labels


def build_map(
    spec,
    merged: dict,
    determined: np.ndarray | None = None,
    labels: np.ndarray | None = None,
    simulated: np.ndarray | None = None,
    stage=None,
) -> xr.Dataset:
    """Assemble the Dataset of a finished sweep from its merged tile arrays.

    Its dims are the sweep's (``spec.dims``: the parameter axes, then the plane's rows
    and columns). ``determined`` (P,) holds the codes of ``checks.determination``;
    without it the map has no ``determined`` variable (a sweep with ``check.labels = off``).
    ``labels`` and ``simulated`` (P,) come from adaptive refinement (``refine.py``): every
    cell's label, and which cells were simulated; the others' metrics are NaN, and the
    map's ``inferred`` variable marks them. ``stage``: the stick band's stage
    (``sweep.StageResult``), whose statistical labels replace the window labels of the
    irregular cells they decide, and whose fields are map variables (``_stage_variables``).
    """
    metrics = merged["metrics"]
    if labels is None:
        labels = label_points(spec, merged)
    else:
        metrics = np.where(simulated[:, None], metrics, np.nan)
    if stage is not None:
        labels = stage.relabel(labels)
    data = _flag_variables(spec, merged, labels, determined, simulated)
    data.update(_metric_variables(spec, metrics))
    if stage is not None:
        data.update(_stage_variables(spec, stage, metrics))
    coords = {axis.name: axis.coordinate() for axis in (*spec.axes, *spec.plane)}
    coords.update(_plane_coordinates(spec))
    attrs = _provenance(spec, merged)
    if stage is not None:  # the stage's settings, as the solver's
        for key, value in dataclasses.asdict(spec.statistics).items():
            attrs[f"statistics_{key}"] = int(value) if isinstance(value, bool) else value
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _flag_variables(spec, merged: dict, labels, determined, simulated) -> dict:
    """The map's integer variables: ``label``, ``status``, and where the sweep has them,
    ``determined`` (the label check) and ``inferred`` (adaptive refinement)."""
    shape, dims = spec.shape, spec.dims
    data = {
        "label": (dims, np.asarray(labels, np.int8).reshape(shape), cf_attributes()),
        "status": (
            dims,
            merged["statuses"].reshape(shape).astype(np.int8),
            {
                "long_name": "kernel status of the run",
                "flag_values": np.arange(len(STATUS_NAMES), dtype=np.int8),
                "flag_meanings": " ".join(STATUS_NAMES),
                **(
                    {"comment": "-1 where the cell was not simulated (see inferred)"}
                    if simulated is not None
                    else {}
                ),
            },
        ),
    }
    if determined is not None:
        from .checks import flag_attributes

        data["determined"] = (
            dims,
            np.asarray(determined, np.int8).reshape(shape),
            flag_attributes(
                spec.check,
                spec.kick_perturbation,
                spec.amplitude_tolerance,
                spec.fraction_tolerance,
            ),
        )
    if simulated is not None:
        data["inferred"] = (
            dims,
            (~np.asarray(simulated, bool)).astype(np.int8).reshape(shape),
            {
                "long_name": "whether the cell's label was inferred instead of simulated",
                "flag_values": np.array([0, 1], np.int8),
                "flag_meanings": "simulated inferred",
                "comment": f"adaptive refinement, grid.refine = {spec.refine} "
                "(drillsweep/refine.py): an inferred cell takes the common label of the "
                "simulated corners around it; its metrics are NaN",
            },
        )
    return data


def _metric_variables(spec, m: np.ndarray) -> dict:
    """The map's float variables from the metrics (P, N_METRICS): the half ranges, the
    metrics with a map variable, the renamed ones, and the linear theory's growth rate."""
    shape, dims = spec.shape, spec.dims

    def var(values, units, long_name):
        return (dims, values, {"units": units, "long_name": long_name})

    data = {}
    for name, top, bottom, units, long_name in HALF_RANGES:
        half_range = 0.5 * (_metric(m, top, shape) - _metric(m, bottom, shape))
        data[name] = var(half_range, units, long_name)
    for metric in METRICS:
        if metric.map_variable:
            data[metric.name] = var(_metric(m, metric.name, shape), metric.unit, metric.long_name)
    for name, (metric_name, long_name) in RENAMED.items():
        unit = METRICS[METRIC_INDEX[metric_name]].unit
        data[name] = var(_metric(m, metric_name, shape), unit, long_name)
    growth = _linear_growth_rates(spec)
    if growth is not None:
        data["linear_growth_rate"] = var(
            growth, "1/s", "growth rate of the linear theory's rightmost root"
        )
        if spec.refine:
            data["linear_growth_rate"][2]["comment"] = (
                f"adaptive refinement ({spec.refine} levels) on its sign: computed where the "
                "sign changes and on a coarse lattice, elsewhere interpolated bilinearly "
                "between computed values of one sign; read its sign, not its value "
                "(maps._refined_growth_rates)"
            )
    return data


def _stage_variables(spec, stage, metrics: np.ndarray) -> dict:
    """The stick band's variables: each cell's motion and finite-time Lyapunov exponent,
    the long-run statistics of its irregular cells with their 95 % intervals (at dt, and
    at dt/2 as ``*_half_step``), the shares of batches with each event, why a cell is
    undetermined, and its replicas' stationary share (``irregular.py``)."""
    from .checks import REASONS
    from .irregular import MOTION_NAMES, PERIODIC, SETTLED, STAGE_INDEX

    shape, dims = spec.shape, spec.dims
    options = spec.statistics

    def field(name):
        return stage.values[:, STAGE_INDEX[name]].reshape(shape)

    motion = np.nan_to_num(stage.values[:, STAGE_INDEX["motion"]]).astype(np.int8)
    window_labels = label_points(spec, {"statuses": np.zeros(len(motion)), "metrics": metrics})
    motion[(motion == 0) & (window_labels == LABEL_CODES["stationary"])] = SETTLED
    motion[(motion == 0) & (metrics[:, METRIC_INDEX["early_stop"]] == 2.0)] = PERIODIC
    data = {
        "motion": (
            dims,
            motion.reshape(shape),
            {
                "long_name": "kind of motion of the cell",
                "flag_values": np.arange(len(MOTION_NAMES), dtype=np.int8),
                "flag_meanings": " ".join(MOTION_NAMES),
                "comment": "settled: the first run died out; periodic: it settled into a "
                "motion, or its twin's finite-time Lyapunov exponent is at most "
                f"{options.irregular_exponent:g} 1/s; irregular: above (drillsweep/irregular.py)",
            },
        ),
        "lyapunov_exponent": (
            dims,
            field("lyapunov_exponent"),
            {
                "units": "1/s",
                "long_name": "largest finite-time Lyapunov exponent",
                "comment": f"twins {options.twin_perturbation:g} apart in the kick over "
                f"{options.horizon:g} s, or until 1e-3 apart (drillsweep/lyapunov.py)",
            },
        ),
        "undetermined_reason": (
            dims,
            stage.reasons.reshape(shape),
            {
                "long_name": "why an irregular cell's statistics leave it undetermined",
                "flag_values": np.arange(len(REASONS), dtype=np.int8),
                "flag_meanings": " ".join(REASONS),
            },
        ),
    }
    data.update(_long_run_variables(spec, field))
    return data


def _long_run_variables(spec, field) -> dict:
    """The long runs' statistics and the replicas' shares (``_stage_variables``);
    ``field(name)`` is a stage field over the grid."""
    from .batch_means import QUANTITIES, SHARES

    dims, options = spec.dims, spec.statistics
    batch = spec.physics.solver.statistics_batch
    data = {}
    for suffix, words in (("", ""), ("_half_step", ", at dt/2")):
        for name, unit, long_name in QUANTITIES:
            data[f"long_run_{name}{suffix}"] = (
                dims,
                field(f"{name}{suffix}"),
                {"units": unit, "long_name": f"long-run {long_name}{words}"},
            )
            data[f"long_run_{name}_interval{suffix}"] = (
                dims,
                field(f"{name}_interval{suffix}"),
                {
                    "units": unit,
                    "long_name": f"half-width of the 95 % batch-means interval of the "
                    f"long-run {long_name}{words}",
                },
            )
        data[f"long_run_converged{suffix}"] = (
            dims,
            field(f"converged{suffix}"),
            {
                "units": "1",
                "long_name": f"1 where the long run's intervals{words} of the fractions and "
                "the mean bit speed are within the tolerances (solver.statistics_*), at its "
                "stop or at the cap, 0 where not",
            },
        )
        data[f"long_run_time{suffix}"] = (
            dims,
            field(f"time{suffix}"),
            {"units": "s", "long_name": f"simulated time of the long run{words}"},
        )
    for name, event in zip(SHARES, ("a stick", "a bounce"), strict=True):
        data[name] = (
            dims,
            field(name),
            {
                "units": "1",
                "long_name": f"share of {batch:g} s batches of the long run with {event}",
            },
        )
    data["stationary_share"] = (
        dims,
        field("stationary_share"),
        {
            "units": "1",
            "long_name": "share of the replicas that end in stationary drilling",
            "comment": f"the first run and {options.replicas} replicas with the kick "
            f"spread over +-{options.replica_spread:g} relatively (basin stability)",
        },
    )
    data["stationary_share_error"] = (
        dims,
        field("stationary_share_error"),
        {"units": "1", "long_name": "standard error of stationary_share"},
    )
    share = field("stationary_share")
    with np.errstate(invalid="ignore"):
        coexisting = (share > 0.0) & (share < 1.0)
    data["coexistence"] = (
        dims,
        coexisting.astype(np.int8),
        {
            "long_name": "whether replicas of the cell end in stationary drilling and in motion",
            "flag_values": np.array([0, 1], np.int8),
            "flag_meanings": "one_state coexisting_states",
        },
    )
    return data


def _provenance(spec, merged: dict) -> dict:
    """The map's attributes: model, plane, version, commit, configuration, compute hosts
    and every solver option that is not an axis."""
    solver = dataclasses.asdict(spec.physics.solver)
    for axis in spec.axes:  # a solver option that is an axis is a coordinate, not one value
        if axis.key.startswith("solver."):
            solver.pop(axis.name)
    return {
        "title": f"drillsweep stability map, {spec.physics.law.model} model",
        "model": spec.physics.law.model,
        "plane": spec.plane_name,
        "drillsweep_version": __version__,
        "git_commit": _git_commit(),
        "created": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
        "config_yaml": spec.config_yaml,
        "fingerprint": spec.fingerprint,
        # processor and compiler of every tile (sweep.compute_host), "; "-separated
        "compute_hosts": "; ".join(sorted(set(merged["hosts"][merged["done"]]))),
        "Conventions": "CF-1.8",
        **{f"solver_{k}": (int(v) if isinstance(v, bool) else v) for k, v in solver.items()},
    }


def _linear_growth_rates(spec) -> np.ndarray | None:
    """The linear theory's growth rate at every point, or None for a law without one."""
    rates, computed = [], {}
    for index, physics in enumerate(spec.slices):
        law, drillstring = physics.law, physics.drillstring
        if law.coupling(drillstring, np.ones(1)) is None:
            return None
        if (law, drillstring) not in computed:  # slices that differ in the solver only
            if spec.refine:
                rate = _refined_growth_rates(spec, index, law)
            elif spec.in_omega0_nu:  # the plane's grid at once, as the linear map computes it
                linear = linear_stability_map(spec.omega0, spec.nu, drillstring, law=law)
                rate = linear["growth_rate"].values.ravel()
            else:
                rate = growth_rates(*spec.slice_points(index), drillstring, law=law)
            computed[law, drillstring] = rate
        rates.append(computed[law, drillstring])
    return np.concatenate(rates).reshape(spec.shape)


def _refined_growth_rates(spec, index: int, law) -> np.ndarray:
    """The growth rate over slice ``index``'s plane by adaptive refinement on its sign.

    The linear theory costs a spectral eigenvalue problem per point (about 0.2 ms), as
    much as the 1000 × 1000 refined map's runs; the rate is a continuous function of the
    plane, and what the map needs of it is where its sign changes. Refinement
    (``refine.refine_values``, with the sweep's levels) computes it on the coarse lattice
    and wherever the sign of a rectangle's corners differs, and interpolates the rest.
    """
    from .refine import refine_values

    omega0, nu = spec.slice_points(index)
    drillstring = spec.slices[index].drillstring

    def compute(flat):
        return growth_rates(omega0[flat], nu[flat], drillstring, law=law)

    values, _ = refine_values(1, spec.plane_shape, spec.refine, compute, lambda x: x < 0.0)
    return values.ravel()


def _plane_coordinates(spec) -> dict:
    """The other plane's coordinates of every point: Ω0 and V0 of the ω0–ν plane, ω0
    and ν of the driller's; over the plane's dims, or all dims where the slices differ."""
    omega0, nu = (values.reshape(spec.shape) for values in spec.flat_points())
    if spec.in_omega0_nu:
        pairs = [
            to_dimensional(*spec.slice_points(k), p.drillstring) for k, p in enumerate(spec.slices)
        ]
        rotation_speed = np.concatenate([p[0] for p in pairs]).reshape(spec.shape)
        feed_velocity = np.concatenate([p[1] for p in pairs]).reshape(spec.shape)
        fields = {
            "rotation_speed": (rotation_speed, "omega0", "rad/s", "top-drive rotation speed Ω0"),
            "feed_velocity": (feed_velocity, "nu", "m/s", "top-drive feed velocity V0"),
        }
    else:
        fields = {
            "omega0": (omega0, None, "1", "ω0 = Ω0/ω_t"),
            "nu": (nu, None, "1", "ν = V0/v_ref of stationary drilling at this weight on bit"),
        }
    coords = {}
    for name, (values, own_dim, units, long_name) in fields.items():
        attrs = {"units": units, "long_name": long_name}
        flat = values.reshape(-1, spec.plane_size)
        if not np.all(flat == flat[0]):  # differs between slices: over every dim
            coords[name] = (spec.dims, values, attrs)
        elif own_dim is not None:  # a function of its own axis only
            line = flat[0].reshape(spec.plane_shape)
            index = spec.dims[-2:].index(own_dim)
            coords[name] = (own_dim, line[:, 0] if index == 0 else line[0], attrs)
        else:
            coords[name] = (spec.dims[-2:], flat[0].reshape(spec.plane_shape), attrs)
    return coords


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
