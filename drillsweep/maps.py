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

from .labels import cf_attributes, classify_many
from .linear_stability import linear_stability_map, stability_boundary
from .outputs import HALF_RANGES, LABEL_CODES, METRIC_INDEX, METRICS, RENAMED, STATUS_NAMES
from .plane import to_dimensional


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
    """Label codes of the flattened grid from the stored statuses and metrics."""
    solver = spec.physics.solver
    return classify_many(
        merged["statuses"], merged["metrics"], solver.stationary_tolerance, solver.bounce_tolerance
    )


def build_map(spec, merged: dict, determined: np.ndarray | None = None) -> xr.Dataset:
    """Assemble the Dataset of a finished sweep from its merged tile arrays.

    ``determined`` (P,) holds the codes of ``checks.determination``; without it the map
    has no ``determined`` variable (a sweep with ``check.labels = off``).
    """
    from . import __version__

    shape = spec.shape
    m = merged["metrics"]
    ds_phys = spec.physics.drillstring
    rotation_speed, feed_velocity = to_dimensional(spec.omega0, spec.nu, ds_phys)
    dims = ("nu", "omega0")

    def var(values, units, long_name):
        return (dims, values, {"units": units, "long_name": long_name})

    data = {
        "label": (dims, label_points(spec, merged).reshape(shape), cf_attributes()),
        "status": (
            dims,
            merged["statuses"].reshape(shape).astype(np.int8),
            {
                "long_name": "kernel status of the run",
                "flag_values": np.arange(len(STATUS_NAMES), dtype=np.int8),
                "flag_meanings": " ".join(STATUS_NAMES),
            },
        ),
    }
    if determined is not None:
        from .checks import flag_attributes

        data["determined"] = (
            dims,
            np.asarray(determined, np.int8).reshape(shape),
            flag_attributes(spec.check, spec.kick_perturbation),
        )
    for name, top, bottom, units, long_name in HALF_RANGES:
        half_range = 0.5 * (_metric(m, top, shape) - _metric(m, bottom, shape))
        data[name] = var(half_range, units, long_name)
    for metric in METRICS:
        if metric.map_variable:
            data[metric.name] = var(_metric(m, metric.name, shape), metric.unit, metric.long_name)
    for name, (metric_name, long_name) in RENAMED.items():
        unit = METRICS[METRIC_INDEX[metric_name]].unit
        data[name] = var(_metric(m, metric_name, shape), unit, long_name)
    law = spec.physics.law
    if law.coupling(ds_phys, np.ones(1)) is not None:
        linear = linear_stability_map(spec.omega0, spec.nu, ds_phys, law=law)
        data["linear_growth_rate"] = var(
            linear["growth_rate"].values, "1/s", "growth rate of the linear theory's rightmost root"
        )
    solver = dataclasses.asdict(spec.physics.solver)
    attrs = {
        "title": f"drillsweep stability map, {spec.physics.law.model} model",
        "model": spec.physics.law.model,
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
    return xr.Dataset(
        data,
        coords={
            "omega0": ("omega0", spec.omega0, {"units": "1", "long_name": "ω0 = Ω0/ω_t"}),
            "nu": ("nu", spec.nu, {"units": "1", "long_name": "ν = V0/v_ref"}),
            "rotation_speed": (
                "omega0",
                np.asarray(rotation_speed),
                {"units": "rad/s", "long_name": "top-drive rotation speed Ω0"},
            ),
            "feed_velocity": (
                "nu",
                np.asarray(feed_velocity),
                {"units": "m/s", "long_name": "top-drive feed velocity V0"},
            ),
        },
        attrs=attrs,
    )


def summarize(stability_map: xr.Dataset) -> str:
    """A few lines on a saved map: model, grid, counts per label, boundary, provenance."""
    ds = stability_map
    lines = [f"{ds.attrs.get('title', 'map')}"]
    for dim in ("omega0", "nu"):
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
    curves = stationary_boundary(ds) if min(ds.sizes.values()) > 1 else []
    if curves:
        points = np.concatenate(curves)
        lines.append(
            f"  stationary boundary: {len(curves)} curve(s), ω0 from {points[:, 0].min():.3g} "
            f"to {points[:, 0].max():.3g}"
        )
    for key in ("drillsweep_version", "git_commit", "created", "compute_hosts", "fingerprint"):
        if key in ds.attrs:
            lines.append(f"  {key}: {ds.attrs[key]}")
    return "\n".join(lines)


def stationary_boundary(stability_map: xr.Dataset) -> list[np.ndarray]:
    """Boundary of the stationary region: a list of (k, 2) arrays of (ω0, ν).

    The curves are the 0.5 contour of the indicator "label == stationary", so they run
    between the cell centres of stationary and non-stationary points.
    """
    indicator = (stability_map["label"] == LABEL_CODES["stationary"]).astype(float)
    return stability_boundary(indicator.to_dataset(name="stationary"), "stationary", 0.5)
