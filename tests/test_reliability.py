"""Reliability of the sweep: every fault is injected and its outcome checked.

Validation before work, failure as data, interruption by signal, a worker killed
mid-tile, damaged tiles, a resume with other settings, an unwritable output and a full
disk.
"""

import errno
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from conftest import FAST
from hydra import compose, initialize_config_dir

from drillsweep import ParameterError
from drillsweep import storage as storage_module
from drillsweep.config import CONFIG_DIR
from drillsweep.labels import LABEL_CODES
from drillsweep.sweep import SweepError, build_map, execute, plan_tiles, run, run_tile, sweep_spec


def _cfg(tmp_path, *overrides, name="m"):
    with initialize_config_dir(config_dir=str(CONFIG_DIR), version_base=None):
        return compose(
            "config",
            overrides=[
                *FAST,
                "model=original",
                f"output.path={tmp_path}/{name}.nc",
                f"output.run_dir={tmp_path}/runs",
                *overrides,
            ],
        )


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("reference")
    stability_map, _, _ = run(_cfg(tmp_path, "parallel.n_jobs=1"))
    return stability_map


def _tiles(tmp_path):
    return sorted((tmp_path / "runs").glob("*/tile-*.npz"))


def test_failure_is_data_and_the_summary_counts_it(tmp_path):
    # far beyond the stability limit of the scheme: every point fails, the sweep goes on
    cfg = _cfg(tmp_path, "drillstring.axial_stiffness=1e12", "parallel.n_jobs=1")
    stability_map, summary, _ = run(cfg)
    assert summary.label_counts["failed"] == stability_map.label.size
    assert (stability_map.label == LABEL_CODES["failed"]).all()
    assert (stability_map.status > 0).all()
    assert "failed" in str(summary)


# A step 40 times finer than FAST's makes each tile take about a tenth of a second, so
# that a SIGTERM sent once two tiles are saved lands while most of the sweep is still to
# run, however busy the machine (with FAST's step the 30 points take well under a second
# of kernel time and the signal could come after the last tile).
SLOW_TILES = ("solver.dt=2.5e-5",)


def _terminate_after_two_tiles(command, tmp_path) -> str:
    """Run ``command``, SIGTERM it once two tiles are saved; its stderr (exit 130)."""
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while len(_tiles(tmp_path)) < 2 and time.monotonic() < deadline:
        time.sleep(0.05)
    process.send_signal(signal.SIGTERM)
    # communicate() returns only when every process holding the pipes has ended: a
    # worker that outlived the interrupted sweep would make it time out
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    return stderr


def test_sigterm_keeps_finished_tiles_and_leaves_no_partial_file(tmp_path):
    command = [
        sys.executable,
        "-m",
        "drillsweep",
        *FAST,
        *SLOW_TILES,
        "model=original",
        "parallel.n_jobs=2",
        "parallel.tile_size=2",
        f"output.path={tmp_path}/m.nc",
        f"output.run_dir={tmp_path}/runs",
    ]
    stderr = _terminate_after_two_tiles(command, tmp_path)
    assert "resume" in stderr
    assert not (tmp_path / "m.nc").exists()
    leftovers = [p for p in tmp_path.rglob("*") if p.name.endswith(".tmp")]
    assert not leftovers
    kept = _tiles(tmp_path)
    assert 2 <= len(kept) < len(plan_tiles(np.arange(30), tile_size=2, n_jobs=2))  # not all
    # the rerun resumes from the kept tiles and gives the uninterrupted map
    stability_map, summary, _ = run(
        _cfg(tmp_path, *SLOW_TILES, "parallel.n_jobs=2", "parallel.tile_size=2")
    )
    assert summary.reused_points == sum(np.load(p)["indices"].size for p in kept)
    uninterrupted, _, _ = run(_cfg(tmp_path / "whole", *SLOW_TILES, "parallel.n_jobs=2"))
    xr.testing.assert_equal(stability_map, uninterrupted)


def test_sigterm_after_the_last_tile_still_ends_cleanly(tmp_path):
    """A SIGTERM while the map is built or written: exit 130, no temporary file, no
    worker left behind, and the rerun writes the map from the saved tiles."""
    command = [
        sys.executable,
        "-c",
        # the signal comes when the map's temporary file is written, before its rename
        "import sys, signal, os; from drillsweep import storage; "
        "publish = storage._publish; "
        "storage._publish = lambda tmp, target: ("
        "str(target).endswith('.nc') and os.kill(os.getpid(), signal.SIGTERM), "
        "publish(tmp, target)); "
        "from drillsweep.cli.sweep import main; sys.argv[0] = 'drillsweep'; main()",
        *FAST,
        "model=original",
        "parallel.n_jobs=2",
        f"output.path={tmp_path}/m.nc",
        f"output.run_dir={tmp_path}/runs",
    ]
    process = subprocess.run(command, capture_output=True, text=True, timeout=60)
    assert process.returncode == 130, process.stderr
    assert not (tmp_path / "m.nc").exists()
    assert not [p for p in tmp_path.rglob("*") if p.name.endswith(".tmp")]
    _, summary, _ = run(_cfg(tmp_path, "parallel.n_jobs=1"))
    assert summary.computed_points == 0 and summary.reused_points == 30


class SuicidalTask:
    """``run_tile``, except that its first call (per flag file) kills its own process.

    The flag path travels with the task, so that reused worker processes see it too.
    """

    def __init__(self, flag: Path):
        self.flag = flag

    def __call__(self, physics, omega0, nu, indices):
        if not self.flag.exists():
            self.flag.write_text("killed")
            os.kill(os.getpid(), signal.SIGKILL)
        return run_tile(physics, omega0, nu, indices)


def test_a_worker_killed_mid_tile_has_its_tile_retried(tmp_path, reference):
    spec = sweep_spec(_cfg(tmp_path, "parallel.n_jobs=2", "parallel.tile_size=4"))
    with pytest.warns(UserWarning, match="worker died"):
        merged, summary = execute(spec, task=SuicidalTask(tmp_path / "flag"))
    assert (tmp_path / "flag").exists()
    assert merged.done.all()
    # no point lost, none duplicated: the tiles on disk partition the grid
    indices = np.concatenate([np.load(p)["indices"] for p in _tiles(tmp_path)])
    assert sorted(indices.tolist()) == list(range(spec.n_points))
    labels = build_map(spec, merged).label.values
    np.testing.assert_array_equal(labels, reference.label.values)


class CountingTask:
    """``run_tile`` that notes every computation of a tile (its first index) in a log, and
    kills its worker in the middle of the first computation of tile ``victim``."""

    def __init__(self, log: Path, victim: int):
        self.log, self.victim = log, victim

    def __call__(self, physics, omega0, nu, indices):
        first = int(indices[0])
        with open(self.log, "a") as log:  # one short line per write: whole lines
            log.write(f"{first}\n")
        if first == self.victim and self.log.read_text().split().count(str(first)) == 1:
            time.sleep(0.5)  # the other worker is busy with a tile of its own meanwhile
            os.kill(os.getpid(), signal.SIGKILL)
        return run_tile(physics, omega0, nu, indices)


def test_a_killed_worker_costs_its_own_tile_only(tmp_path, reference):
    spec = sweep_spec(_cfg(tmp_path, *SLOW_TILES, "parallel.n_jobs=2", "parallel.tile_size=2"))
    tiles = plan_tiles(np.arange(spec.n_points), spec.tile_size, spec.n_jobs)
    victim = int(tiles[len(tiles) // 2][0])
    log = tmp_path / "computations.log"
    with pytest.warns(UserWarning, match="worker died"):
        merged, summary = execute(spec, task=CountingTask(log, victim))
    computed = [int(x) for x in log.read_text().split()]
    counts = {int(tile[0]): computed.count(int(tile[0])) for tile in tiles}
    assert counts[victim] == 2
    assert all(count == 1 for first, count in counts.items() if first != victim), counts
    assert merged.done.all() and summary.computed_tiles == len(tiles)


def test_a_worker_that_died_while_idle_is_replaced_before_the_next_sweep(tmp_path, reference):
    from drillsweep.sweep import executors

    execute(sweep_spec(_cfg(tmp_path / "first", "parallel.n_jobs=2")))
    for worker in executors._WORKERS:  # both idle now, kept for the next sweep
        for pid in list(worker._processes):
            os.kill(pid, signal.SIGKILL)
    time.sleep(0.5)
    merged, _ = execute(sweep_spec(_cfg(tmp_path / "second", "parallel.n_jobs=2")))
    assert merged.done.all()


@pytest.mark.slow  # three sweeps from the command line (about 1 min)
def test_a_sweep_with_a_third_axis_resumes_after_sigterm_to_the_uninterrupted_map(tmp_path):
    axis = "+axes.model.crushing_angle=[120.0,150.0]"
    command = [sys.executable, "-m", "drillsweep", *FAST, *SLOW_TILES, axis, "model=improved",
               "parallel.n_jobs=2", "parallel.tile_size=4", f"output.path={tmp_path}/m.nc",
               f"output.run_dir={tmp_path}/runs"]  # fmt: skip
    _terminate_after_two_tiles(command, tmp_path)
    kept = _tiles(tmp_path)
    assert 2 <= len(kept) < 2 * len(plan_tiles(np.arange(30), tile_size=4, n_jobs=2))
    resumed = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert f"{sum(np.load(p)['indices'].size for p in kept)} reused" in resumed.stdout
    whole = [c.replace(str(tmp_path), str(tmp_path / "whole")) for c in command]
    assert subprocess.run(whole, capture_output=True, text=True, timeout=300).returncode == 0
    with xr.open_dataset(tmp_path / "m.nc") as a, xr.open_dataset(tmp_path / "whole/m.nc") as b:
        assert a.label.dims == ("crushing_angle", "nu", "omega0")
        xr.testing.assert_equal(a.drop_attrs(), b.drop_attrs())


def test_a_three_dimensional_sweep_gives_the_same_map_on_dask_and_on_loky(tmp_path):
    axis = "+axes.drillstring.axial_damping_ratio=[0.05,0.1]"
    maps = {
        backend: run(_cfg(tmp_path / backend, axis, f"parallel={backend}", "parallel.n_jobs=2"))[0]
        for backend in ("local", "dask")
    }
    assert maps["dask"].label.dims == ("axial_damping_ratio", "nu", "omega0")
    xr.testing.assert_equal(maps["local"].drop_attrs(), maps["dask"].drop_attrs())


@pytest.mark.parametrize("damage", ["truncate", "flip", "garbage"])
def test_a_damaged_tile_is_detected_and_recomputed(tmp_path, reference, damage):
    cfg = _cfg(tmp_path, "parallel.n_jobs=1", "parallel.tile_size=4")
    run(cfg)
    victim = _tiles(tmp_path)[0]
    lost = np.load(victim)["indices"].size
    raw = victim.read_bytes()
    if damage == "truncate":
        victim.write_bytes(raw[: len(raw) // 2])
    elif damage == "garbage":
        victim.write_bytes(b"not a tile at all")
    else:  # flip one byte inside the metrics, keeping the archive readable
        with np.load(victim) as data:
            arrays = {k: data[k] for k in data.files}
        arrays["metrics"] = arrays["metrics"].copy()
        arrays["metrics"].flat[3] += 1.0
        np.savez(victim, **arrays)
    with pytest.warns(UserWarning, match="set aside"):
        stability_map, summary, _ = run(cfg)
    assert summary.computed_points == lost
    assert list((tmp_path / "runs").glob("*/*.damaged"))
    xr.testing.assert_equal(stability_map, reference)


def test_a_resume_with_other_settings_does_not_mix_and_says_what_differs(tmp_path):
    run(_cfg(tmp_path, "parallel.n_jobs=1"))
    with pytest.warns(UserWarning, match=r"solver\.dt: 0\.001 -> 0\.0005") as record:
        _, summary, _ = run(_cfg(tmp_path, "parallel.n_jobs=1", "solver.dt=5e-4"))
    assert "not mixed" in str(record[0].message)
    assert summary.reused_points == 0


def test_a_rerun_after_a_change_of_the_numerics_code_says_so(tmp_path, monkeypatch):
    from drillsweep.sweep import physics

    run(_cfg(tmp_path, "parallel.n_jobs=1"))
    monkeypatch.setattr(physics, "NUMERICS_DIGEST", "another version of the kernel")
    with pytest.warns(UserWarning, match="another version of the numerics code"):
        _, summary, _ = run(_cfg(tmp_path, "parallel.n_jobs=1"))
    assert summary.reused_points == 0


def test_same_configuration_gives_bit_identical_maps(tmp_path, reference):
    again, _, _ = run(_cfg(tmp_path, "parallel.n_jobs=2", "parallel.tile_size=3"))
    for name in reference.data_vars:
        np.testing.assert_array_equal(again[name].values, reference[name].values)


def test_an_unwritable_output_fails_before_any_work(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    cfg = _cfg(tmp_path, f"output.path={blocker}/m.nc", "parallel.n_jobs=1")
    with pytest.raises(ParameterError, match="output.path"):
        run(cfg)
    assert not _tiles(tmp_path)


def test_a_full_disk_stops_with_a_clear_error_and_loses_nothing(tmp_path, reference, monkeypatch):
    cfg = _cfg(tmp_path, "parallel.n_jobs=1", "parallel.tile_size=4")
    real_save = storage_module.save_tile
    calls = {"n": 0}

    def save_until_full(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] > 2:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real_save(*args, **kwargs)

    monkeypatch.setattr("drillsweep.sweep.runner.save_tile", save_until_full)
    with pytest.raises(SweepError, match="No space left on device.*run the same command"):
        run(cfg)
    assert len(_tiles(tmp_path)) == 2
    assert not [p for p in tmp_path.rglob("*") if p.name.endswith(".tmp")]
    monkeypatch.setattr("drillsweep.sweep.runner.save_tile", real_save)
    stability_map, summary, _ = run(cfg)
    assert summary.reused_points > 0
    xr.testing.assert_equal(stability_map, reference)


OTHER_HOST = "othercpu x86_64-unknown-linux-gnu features 00000000, numba 0 (llvmlite 0)"


class OtherHostTask:
    """``run_tile`` in a worker whose ``compute_host`` names another machine."""

    def __call__(self, physics, omega0, nu, indices):
        from drillsweep.sweep import tasks

        real = tasks.compute_host
        tasks.compute_host = lambda: OTHER_HOST  # in this worker process only
        try:
            return run_tile(physics, omega0, nu, indices)
        finally:
            tasks.compute_host = real


def test_the_map_names_the_processor_and_compiler_of_its_tiles(reference):
    import llvmlite
    import llvmlite.binding

    from drillsweep.sweep import tasks

    assert reference.attrs["compute_hosts"] == tasks.compute_host()  # one kind of host
    if "NUMBA_CPU_NAME" not in os.environ:
        assert reference.attrs["compute_hosts"].startswith(llvmlite.binding.get_host_cpu_name())
    assert f"llvmlite {llvmlite.__version__}" in reference.attrs["compute_hosts"]


def test_tiles_from_another_processor_are_reused_and_the_map_lists_both(tmp_path, reference):
    from drillsweep.sweep import tasks

    cfg = _cfg(tmp_path, "parallel.n_jobs=2", "parallel.tile_size=4")
    run(cfg)
    for path in _tiles(tmp_path)[::2]:
        path.unlink()
    spec = sweep_spec(cfg)
    # the host is taken in the worker that computes the tile, not in this process
    with pytest.warns(UserWarning, match="2 kinds of processor or compiler"):
        merged, summary = execute(spec, task=OtherHostTask())
    assert 0 < summary.reused_points < spec.n_points
    stability_map = build_map(spec, merged)
    hosts = stability_map.attrs["compute_hosts"].split("; ")
    assert sorted(hosts) == sorted([tasks.compute_host(), OTHER_HOST])
    stored = {str(np.load(p)["host"]) for p in _tiles(tmp_path)}
    assert stored == {tasks.compute_host(), OTHER_HOST}
    xr.testing.assert_equal(stability_map, reference)


def _old_checksum(arrays, fingerprint):
    # the arrays' checksum of a tile, written out independently of storage.py
    import hashlib

    digest = hashlib.sha256(fingerprint.encode())
    for name in ("indices", "statuses", "metrics"):
        array = np.ascontiguousarray(arrays[name])
        digest.update(name.encode())
        digest.update(str(array.dtype).encode() + str(array.shape).encode())
        digest.update(array.tobytes())
    return digest.hexdigest()


def test_a_tile_without_a_host_is_valid_and_counts_as_unknown(tmp_path):
    arrays = {
        "indices": np.array([0, 2]),
        "statuses": np.zeros(2, dtype=np.int8),
        "metrics": np.zeros((2, 3)),
    }
    checksum = _old_checksum(arrays, "fp")
    np.savez(tmp_path / "tile-old.npz", fingerprint="fp", checksum=checksum, **arrays)
    storage_module.save_tile(
        tmp_path, "fp", np.array([1]), arrays["statuses"][:1], arrays["metrics"][:1],
        host="somecpu",
    )  # fmt: skip
    merged = storage_module.load_tiles(tmp_path, "fp", 3, 3)
    assert merged.done.all()
    assert list(merged.hosts) == ["unknown", "somecpu", "unknown"]
    assert not list(tmp_path.glob("*.damaged"))
    # and the new tile keeps the arrays' checksum of the host-less format
    (new,) = [p for p in tmp_path.glob("tile-*.npz") if p.name != "tile-old.npz"]
    with np.load(new) as data:
        assert str(data["checksum"]) == _old_checksum(data, "fp")


def test_a_tile_whose_host_was_changed_is_set_aside(tmp_path):
    indices, statuses, metrics = np.array([0]), np.zeros(1, dtype=np.int8), np.zeros((1, 3))
    path = storage_module.save_tile(tmp_path, "fp", indices, statuses, metrics, host="a")
    with np.load(path) as data:
        members = {name: data[name] for name in data.files}
    members["host"] = np.array("b")
    np.savez(path, **members)
    with pytest.warns(UserWarning, match="compute host does not match"):
        merged = storage_module.load_tiles(tmp_path, "fp", 1, 3)
    assert not merged.done.any()


@pytest.mark.parametrize("host", ["", "a; b", "a\0", " a"])
def test_a_host_that_cannot_be_stored_unchanged_is_refused(tmp_path, host):
    with pytest.raises(ValueError, match="compute host"):
        storage_module.save_tile(
            tmp_path, "fp", np.array([0]), np.zeros(1, np.int8), np.zeros((1, 3)), host=host,
        )  # fmt: skip


def test_a_change_of_a_label_rule_relabels_saved_tiles_without_simulating(tmp_path):
    first, summary, _ = run(_cfg(tmp_path, "parallel.n_jobs=1"))
    assert summary.computed_points == first.label.size
    # a looser stationary tolerance (the median deviation of the oscillating cells): the
    # same fingerprint, so the same tiles, labelled anew
    oscillating = first.label == LABEL_CODES["oscillating"]
    tolerance = float(first.residual_deviation.where(oscillating).median())
    looser, summary, _ = run(
        _cfg(tmp_path, "parallel.n_jobs=1", f"solver.stationary_tolerance={tolerance}")
    )
    assert summary.computed_points == 0 and summary.reused_points == first.label.size
    stationary = LABEL_CODES["stationary"]
    relabelled = (first.label != stationary) & (looser.label == stationary)
    assert int(relabelled.sum()) > 0
    # exactly the cells whose stored deviation the new rule admits, and no others
    admits = (first.residual_deviation <= tolerance) & oscillating
    xr.testing.assert_equal(relabelled, admits)
    for name in ("rotation_speed_amplitude", "residual_deviation", "steps"):
        xr.testing.assert_equal(first[name], looser[name])
    # the decay rule's constants are classification options too: any fall of the
    # deviation between the window's halves, at any size, now counts as a resolved
    # decay; again the same tiles, and exactly the oscillating cells whose stored
    # deviation fell are relabelled
    loose, summary, _ = run(
        _cfg(tmp_path, "parallel.n_jobs=1", "solver.decay_rate=1e-9", "solver.decay_ceiling=1.0")
    )
    assert summary.computed_points == 0
    fell = oscillating & (first.residual_deviation < first.deviation_first_half)
    assert int(fell.sum()) > 0
    xr.testing.assert_equal((first.label != stationary) & (loose.label == stationary), fell)
