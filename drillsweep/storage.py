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
    """Write ``dataset`` to ``path`` via a temporary file in the same directory and a rename."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    handle, tmp_name = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    os.close(handle)
    try:
        dataset.to_netcdf(tmp_name, engine="netcdf4")
        _publish(tmp_name, target)
    except BaseException:
        Path(tmp_name).unlink(missing_ok=True)
        raise
    return target


def open_map(path: str | os.PathLike) -> xr.Dataset:
    """Open a map written by drillsweep (loaded into memory, file closed)."""
    with xr.open_dataset(path) as dataset:
        return dataset.load()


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


def load_tiles(run_dir: Path, fingerprint: str, n_points: int, n_metrics: int) -> dict:
    """Merge every valid saved tile of ``run_dir``; a damaged or foreign tile is set aside.

    Returns arrays ``statuses`` (int8), ``metrics`` (float64,
    (n_points, n_metrics)), ``done`` (bool) and ``hosts`` (str: the compute host of
    each point's tile, ``""`` where none is done) over the flattened grid.
    """
    merged = {
        "statuses": np.full(n_points, -1, dtype=np.int8),
        "metrics": np.full((n_points, n_metrics), np.nan),
        "done": np.zeros(n_points, dtype=bool),
        "hosts": np.full(n_points, "", dtype=object),
    }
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
        idx = arrays["indices"]
        merged["statuses"][idx] = arrays["statuses"]
        merged["metrics"][idx] = arrays["metrics"]
        merged["done"][idx] = True
        merged["hosts"][idx] = UNKNOWN_HOST if host is None else host
    return merged
