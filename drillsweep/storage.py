"""Storage: labelled maps as NetCDF and the finished tiles of a sweep.

Everything is written to a temporary file in the target directory and renamed into
place, so a reader never sees half a file and an interrupted write leaves nothing
behind. Tiles carry the fingerprint of the configuration that computed them and a
checksum of their contents; a tile that fails either check is set aside, never used.
"""

import hashlib
import os
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr


def _publish(tmp_name: str, target: Path) -> None:
    """Give a finished temporary file the usual permissions and rename it into place."""
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp_name, 0o666 & ~umask)
    os.replace(tmp_name, target)


def write_dataset(dataset: xr.Dataset, path: str | os.PathLike) -> Path:
    """Write ``dataset`` to ``path`` via a temporary file in the same directory and a rename.

    Every variable is deflated (NetCDF-4's zlib, level 4, lossless): a map with the stick
    band's stage is NaN outside the band in most of its variables, and shrinks to a
    fraction of its size; the values read back are the same to the bit."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    handle, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(handle)
    encoding = {
        name: {"zlib": True, "complevel": 4}
        for name, variable in dataset.variables.items()
        if variable.dtype.kind in "biuf"  # numbers; strings and times as they are
    }
    try:
        dataset.to_netcdf(tmp_name, engine="netcdf4", encoding=encoding)
        _publish(tmp_name, target)
    except BaseException:
        Path(tmp_name).unlink(missing_ok=True)
        raise
    return target


def open_map(path: str | os.PathLike) -> xr.Dataset:
    """Open a map written by drillsweep (loaded into memory, file closed)."""
    with xr.open_dataset(path) as dataset:
        return dataset.load()


# the configuration's keys that do not change a map's values (prefixes): never a dim of
# ``open_maps``, and not what the sweep compares with an earlier run of the same output
NOT_PHYSICS = ("output.", "parallel.", "check.", "hydra.")


def flatten(tree, prefix="") -> dict:
    """A nested mapping as one level of dotted keys: {"model.n_rows": 6}."""
    if isinstance(tree, dict):
        out = {}
        for key, value in tree.items():
            out.update(flatten(value, f"{prefix}{key}."))
        return out
    return {prefix[:-1]: tree}


def map_settings(stability_map: xr.Dataset) -> dict:
    """The configuration a map was computed with, flat: {"model.crushing_angle": 135.0}."""
    import yaml

    return flatten(yaml.safe_load(stability_map.attrs.get("config_yaml", "")) or {})


def open_maps(paths) -> xr.Dataset:
    """Open several maps as one Dataset, stacked along every setting in which they differ.

    ``paths`` is a path, a glob (``"results/sweep/map_*.nc"``) or a list of either. Each
    configuration key whose value differs between the maps (e.g. ``model.crushing_angle``
    after ``drillsweep -m model.crushing_angle=120,135,150``) becomes a dim named by its
    last part (``crushing_angle``; ``model.name`` becomes ``model``), with the unit and
    long name of the sweep's axes (``axes.py``); the maps must cover the same grid.
    """
    import glob

    from .axes import describe
    from .validation import ParameterError

    patterns = [paths] if isinstance(paths, str | os.PathLike) else list(paths)
    files = sorted({f for p in patterns for f in (glob.glob(str(p)) or [str(p)])})
    missing = [f for f in files if not Path(f).is_file()]
    if not files or missing:
        raise ParameterError("paths", missing or paths, "paths or globs of drillsweep maps")
    maps = [open_map(f) for f in files]
    if len(maps) == 1:
        return maps[0]
    settings = [map_settings(m) for m in maps]
    # the settings every map has (a law's own options, keys of newer versions aside),
    # with one number or word each, that differ between them
    common = set.intersection(*(set(s) for s in settings))
    keys = sorted(
        key
        for key in common
        if not key.startswith(NOT_PHYSICS)
        and all(isinstance(s[key], int | float | str) for s in settings)
        and len({repr(s[key]) for s in settings}) > 1
    )
    if not keys:
        raise ParameterError("paths", files, "maps of sweeps that differ in some setting")
    names = {key: "model" if key == "model.name" else key.rsplit(".", 1)[-1] for key in keys}
    if len(set(names.values())) < len(names):  # the same field of two sections
        names = {key: key.replace(".", "_") for key in keys}
    try:
        stacked = [
            stability_map.expand_dims({name: [setting[key]] for key, name in names.items()})
            for stability_map, setting in zip(maps, settings, strict=True)
        ]
        combined = xr.combine_by_coords(
            stacked,
            combine_attrs="drop_conflicts",
            coords="different",
            compat="no_conflicts",
            join="exact",
        )
    except ValueError as error:
        reason = " ".join(str(error).split())
        raise ParameterError("paths", files, f"maps that stack ({reason})") from None
    for key, name in names.items():
        unit, long_name = describe(key)
        combined[name].attrs.update(units=unit, long_name=long_name, config_key=key)
    return combined


# ---- tiles of a sweep ------------------------------------------------------------------

TILE_ARRAYS = ("indices", "statuses", "metrics")  # labels are decided when a map is built


UNKNOWN_HOST = "unknown"  # the compute host of a tile saved before tiles recorded it


def _checksum(arrays: dict, fingerprint: str) -> str:
    digest = hashlib.sha256(fingerprint.encode())
    for name in TILE_ARRAYS:
        array = np.ascontiguousarray(arrays[name])
        digest.update(name.encode())
        digest.update(str(array.dtype).encode() + str(array.shape).encode())
        digest.update(array.tobytes())
    return digest.hexdigest()


def _host_checksum(checksum: str, host: str) -> str:
    # a member of its own beside the arrays' checksum, so that a tile without a host (the
    # format before hosts were recorded) keeps a valid checksum of its arrays
    return hashlib.sha256(f"{checksum}\nhost\n{host}".encode()).hexdigest()


def check_host(host: str) -> str:
    """``host`` if it can be stored and listed unchanged, else a ValueError."""
    if not host or "; " in host or "\0" in host or host != host.strip():
        raise ValueError(
            f"compute host {host!r}: must be non-empty, without '; ', NUL or surrounding "
            "blanks (it is stored in tiles and listed in the map's compute_hosts)"
        )
    return host


def save_tile(
    run_dir: Path, fingerprint: str, indices, statuses, metrics, host: str | None = None
) -> Path:
    """Save one finished tile atomically (temporary file, fsync, rename), with a checksum.

    ``host`` names the processor and compiler that computed it (``sweep.compute_host``),
    with a checksum of its own over it and the arrays' checksum.
    """
    arrays = {"indices": indices, "statuses": statuses, "metrics": metrics}
    name = hashlib.sha256(np.ascontiguousarray(indices).tobytes()).hexdigest()[:16]
    target = Path(run_dir) / f"tile-{name}.npz"
    handle, tmp_name = tempfile.mkstemp(prefix=".tile-", suffix=".tmp", dir=run_dir)
    checksum = _checksum(arrays, fingerprint)
    extra = {}
    if host is not None:
        extra = {
            "host": np.array(check_host(host)),
            "host_checksum": np.array(_host_checksum(checksum, host)),
        }
    try:
        with os.fdopen(handle, "wb") as stream:
            np.savez(
                stream,
                fingerprint=np.array(fingerprint),
                checksum=np.array(checksum),
                **extra,
                **arrays,
            )
            stream.flush()
            os.fsync(stream.fileno())
        _publish(tmp_name, target)
    except BaseException:
        Path(tmp_name).unlink(missing_ok=True)
        raise
    return target


@dataclass(frozen=True)
class TileResult:
    """One finished tile, as a worker hands it back: the flat ``indices`` of its points in
    the grid, their kernel ``statuses`` (int8) and values (``metrics``, (n, n_values)),
    the ``seconds`` spent in the compiled kernel and the worker's compute ``host``."""

    indices: np.ndarray
    statuses: np.ndarray
    metrics: np.ndarray
    seconds: float = 0.0
    host: str = UNKNOWN_HOST


@dataclass
class SweepResults:
    """The results of a sweep's points over its flattened grid, as the saved tiles hold
    them: ``statuses`` (int8, -1 where none is done), ``metrics`` (float64, (P, n_values),
    NaN where none is done), ``done`` (bool) and ``hosts`` (str: the compute host of each
    point's tile, ``""`` where none is done)."""

    statuses: np.ndarray
    metrics: np.ndarray
    done: np.ndarray
    hosts: np.ndarray

    @classmethod
    def empty(cls, n_points: int, n_values: int) -> "SweepResults":
        return cls(
            statuses=np.full(n_points, -1, dtype=np.int8),
            metrics=np.full((n_points, n_values), np.nan),
            done=np.zeros(n_points, dtype=bool),
            hosts=np.full(n_points, "", dtype=object),
        )

    def merge(self, tile: TileResult) -> None:
        """Take a tile's points in (in place)."""
        self.statuses[tile.indices] = tile.statuses
        self.metrics[tile.indices] = tile.metrics
        self.done[tile.indices] = True
        self.hosts[tile.indices] = tile.host


def load_tiles(run_dir: Path, fingerprint: str, n_points: int, n_metrics: int) -> SweepResults:
    """Merge every valid saved tile of ``run_dir``; a damaged or foreign tile is set aside.

    Returns the ``SweepResults`` of the flattened grid of ``n_points``, ``n_metrics``
    values per point.
    """
    merged = SweepResults.empty(n_points, n_metrics)
    for path in sorted(Path(run_dir).glob("tile-*.npz")):
        problem = None
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {name: data[name] for name in TILE_ARRAYS}
                stored_fingerprint = str(data["fingerprint"])
                checksum = str(data["checksum"])
                host = host_checksum = None
                if "host" in data.files:
                    host, host_checksum = str(data["host"]), str(data["host_checksum"])
            if stored_fingerprint != fingerprint:
                problem = "it was computed for another configuration"
            elif checksum != _checksum(arrays, fingerprint):
                problem = "its checksum does not match its contents"
            elif host is not None and host_checksum != _host_checksum(checksum, host):
                problem = "the checksum of its compute host does not match"
            elif arrays["metrics"].shape != (arrays["indices"].size, n_metrics) or (
                arrays["indices"].size
                and not 0 <= arrays["indices"].min() <= arrays["indices"].max() < n_points
            ):
                problem = "its shape does not fit this grid"
        except Exception as error:  # truncated, not a zip, missing arrays, ...
            problem = f"it cannot be read ({type(error).__name__}: {error})"
        if problem:
            quarantine = path.with_suffix(".damaged")
            os.replace(path, quarantine)
            warnings.warn(
                f"tile {path.name} set aside as {quarantine.name}: {problem}", stacklevel=2
            )
            continue
        merged.merge(TileResult(**arrays, host=UNKNOWN_HOST if host is None else host))
    return merged
