"""The assembly of a sweep's map: one ``xarray.Dataset`` over the sweep's dims.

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

from .._version import __version__
from ..checks import flag_attributes
from ..labels import cf_attributes
from ..outputs import HALF_RANGES, METRIC_INDEX, METRICS, RENAMED, STATUS_NAMES
from ..plane import to_dimensional
from ..storage import SweepResults
from .labelling import label_points
from .spec import SweepSpec
from .stick_band import StageResult, stage_variables
from .theory import linear_growth_rates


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


def build_map(
    spec: SweepSpec,
    merged: SweepResults,
    determined: np.ndarray | None = None,
    labels: np.ndarray | None = None,
    simulated: np.ndarray | None = None,
    stage: StageResult | None = None,
) -> xr.Dataset:
    """Assemble the Dataset of a finished sweep from its merged results.

    Its dims are the sweep's (``spec.dims``: the parameter axes, then the plane's rows
    and columns). ``determined`` (P,) holds the codes of ``checks.determination``;
    without it the map has no ``determined`` variable (a sweep with ``check.labels = off``).
    ``labels`` and ``simulated`` (P,) come from adaptive refinement (``refine.py``): every
    cell's label, and which cells were simulated; the others' metrics are NaN, and the
    map's ``inferred`` variable marks them. ``stage``: the stick band's stage
    (``stick_band.StageResult``), whose statistical labels replace the window labels of
    the irregular cells they decide, and whose fields are map variables
    (``stick_band.stage_variables``).
    """
    metrics = merged.metrics
    if labels is None:
        labels = label_points(spec, merged)
    else:
        metrics = np.where(simulated[:, None], metrics, np.nan)
    if stage is not None:
        labels = stage.relabel(labels)
    data = _flag_variables(spec, merged, labels, determined, simulated)
    data.update(_metric_variables(spec, metrics))
    if stage is not None:
        data.update(stage_variables(spec, stage, metrics))
    coords = {axis.name: axis.coordinate() for axis in (*spec.axes, *spec.plane)}
    coords.update(_plane_coordinates(spec))
    attrs = _provenance(spec, merged)
    if stage is not None:  # the stage's settings, as the solver's
        for key, value in dataclasses.asdict(spec.statistics).items():
            attrs[f"statistics_{key}"] = int(value) if isinstance(value, bool) else value
    return xr.Dataset(data, coords=coords, attrs=attrs)


def _flag_variables(spec: SweepSpec, merged: SweepResults, labels, determined, simulated):
    """The map's integer variables: ``label``, ``status``, and where the sweep has them,
    ``determined`` (the label check) and ``inferred`` (adaptive refinement)."""
    shape, dims = spec.shape, spec.dims
    data = {
        "label": (dims, np.asarray(labels, np.int8).reshape(shape), cf_attributes()),
        "status": (
            dims,
            merged.statuses.reshape(shape).astype(np.int8),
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


def _metric_variables(spec: SweepSpec, m: np.ndarray) -> dict:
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
    growth = linear_growth_rates(spec)
    if growth is not None:
        data["linear_growth_rate"] = var(
            growth, "1/s", "growth rate of the linear theory's rightmost root"
        )
        if spec.refine:
            data["linear_growth_rate"][2]["comment"] = (
                f"adaptive refinement ({spec.refine} levels) on its sign: computed where the "
                "sign changes and on a coarse lattice, elsewhere interpolated bilinearly "
                "between computed values of one sign; read its sign, not its value "
                "(sweep.theory)"
            )
    return data


def _provenance(spec: SweepSpec, merged: SweepResults) -> dict:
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
        # processor and compiler of every tile (sweep.tasks.compute_host), "; "-separated
        "compute_hosts": "; ".join(sorted(set(merged.hosts[merged.done]))),
        "Conventions": "CF-1.8",
        **{f"solver_{k}": (int(v) if isinstance(v, bool) else v) for k, v in solver.items()},
    }


def _plane_coordinates(spec: SweepSpec) -> dict:
    """The other plane's coordinates of every point: Ω0 and V0 of the ω0–ν plane, ω0
    and ν of the driller's; over the plane's dims, or all dims where the slices differ."""
    per_slice = [spec.slice_points(k) for k in range(len(spec.slices))]
    omega0, nu = (
        np.concatenate(values).reshape(spec.shape) for values in zip(*per_slice, strict=True)
    )
    if spec.in_omega0_nu:
        pairs = [
            to_dimensional(*points, p.drillstring)
            for points, p in zip(per_slice, spec.slices, strict=True)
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
