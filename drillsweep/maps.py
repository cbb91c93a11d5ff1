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

from . import kernel
from .labels import LABEL_CODES, cf_attributes
from .linear_stability import linear_stability_map, stability_boundary
from .plane import to_dimensional

# map variables that are half the range of a window metric: (name, (max, min), units, long_name)
HALF_RANGES = (
    (
        "rotation_speed_amplitude",
        (kernel.M_SPEED_MAX, kernel.M_SPEED_MIN),
        "rad/s",
        "half the peak-to-peak bit rotation speed over the evaluation window",
    ),
    (
        "depth_of_cut_amplitude",
        (kernel.M_DEPTH_MAX, kernel.M_DEPTH_MIN),
        "m",
        "half the peak-to-peak depth of cut per revolution over the evaluation window",
    ),
)
# map variables that are window metrics as they are: (name, metric, units, long_name)
METRICS = (
    ("rotation_speed_mean", kernel.M_SPEED_MEAN, "rad/s", "mean bit rotation speed"),
    ("depth_of_cut_mean", kernel.M_DEPTH_MEAN, "m", "mean depth of cut per revolution"),
    ("stick_fraction", kernel.M_STICK_FRACTION, "1", "time fraction in torsional stick"),
    ("bounce_fraction", kernel.M_LOOSE_FRACTION, "1", "time fraction out of contact (d <= 0)"),
    ("rest_fraction", kernel.M_REST_FRACTION, "1", "time fraction axially at rest"),
    ("penetration_rate", kernel.M_PENETRATION_RATE, "m/s", "mean rate of penetration"),
    (
        "residual_deviation",
        kernel.M_DEVIATION_SECOND,
        "1",
        "max relative deviation from stationary drilling, second half of the window",
    ),
    ("steps", kernel.M_STEPS, "1", "time steps taken"),
)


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


def _metric(metrics: np.ndarray, index: int, shape) -> np.ndarray:
    return metrics[:, index].reshape(shape)


def build_map(spec, merged: dict) -> xr.Dataset:
    """Assemble the Dataset of a finished sweep from its merged tile arrays."""
    from . import __version__

    shape = spec.shape
    m = merged["metrics"]
    ds_phys = spec.physics.drillstring
    rotation_speed, feed_velocity = to_dimensional(spec.omega0, spec.nu, ds_phys)
    dims = ("nu", "omega0")

    def var(values, units, long_name):
        return (dims, values, {"units": units, "long_name": long_name})

    data = {
        "label": (dims, merged["labels"].reshape(shape).astype(np.int8), cf_attributes()),
        "status": (
            dims,
            merged["statuses"].reshape(shape).astype(np.int8),
            {
                "long_name": "kernel status of the run",
                "flag_values": np.arange(len(kernel.STATUS_NAMES), dtype=np.int8),
                "flag_meanings": " ".join(kernel.STATUS_NAMES),
            },
        ),
    }
    for name, (top, bottom), units, long_name in HALF_RANGES:
        half_range = 0.5 * (_metric(m, top, shape) - _metric(m, bottom, shape))
        data[name] = var(half_range, units, long_name)
    for name, index, units, long_name in METRICS:
        data[name] = var(_metric(m, index, shape), units, long_name)
    if spec.physics.law.model == "original":
        linear = linear_stability_map(spec.omega0, spec.nu, ds_phys)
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


def stationary_boundary(stability_map: xr.Dataset) -> list[np.ndarray]:
    """Boundary of the stationary region: a list of (k, 2) arrays of (ω0, ν).

    The curves are the 0.5 contour of the indicator "label == stationary", so they run
    between the cell centres of stationary and non-stationary points.
    """
    indicator = (stability_map["label"] == LABEL_CODES["stationary"]).astype(float)
    return stability_boundary(indicator.to_dataset(name="stationary"), "stationary", 0.5)
