"""Headline: wall time of the Fig. 5 maps of both models, 200 × 200, at the converged step.

Runs the command a user types, ``python -m drillsweep -m +experiment=fig5
model=original,improved``, in a subprocess with its maps and tiles in a temporary
directory, and times it from start to exit (interpreter start, configuration, worker
start-up, numba cache loading and writing the NetCDF maps included). The step is the
default dt = 1 ms, the one whose maps change in 0.4 % (original) and 1.2 % (improved) of
the cells at dt/2 (``make paper``, results/paper/numbers.json). The maps are then
compared cell by cell with the committed ones in results/paper/, which ``make paper``
computed with the same code: the headline is only a headline if it is the same map.
Where the committed map's check calls a cell undetermined, rounding alone (another host
or compiler, a kernel change that moves the last bit) may move its label; the cells it
calls determined must all agree, and are counted apart.
The machines are virtual: the share of CPU time the host took for other guests during
the run ("steal", from /proc/stat) is recorded beside the wall time, since a wall time
is only comparable between runs with similar steal.

Beside it, the floor-based limit of the same run: the floor loop of
``kernel_floor.py`` (no physics, the same state and delayed look-up; with the improved
law's row phases for that model) is timed in this process just before the sweep, and
points × mean steps per point × its ns per step ÷ the 2 workers, summed over the
models, is the time the maps' first runs would take if every step cost the floor. It
leaves out what the label check adds (the candidate cells run again with a perturbed
kick, and those that keep their motion again at dt/2), process start-up and writing
the maps; ``wall_over_floor_limit`` is the ratio.

Where the time goes: per model, each phase of the sweep (its first runs, the check's
rerun with the kick changed and its rerun at dt/2) with its points, its steps (summed
from its tiles), its wall time and the share of the workers' time spent in the kernel
(both from the summary line the sweep writes to its log beside the map). The steps of
every phase at the floor's ns per step ÷ the workers give ``floor_limit_all_steps_seconds``:
what the whole command would take if every step of every phase cost the floor and
nothing else took time.
"""

import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import xarray as xr
from kernel_floor import floor_ns_per_step
from report import cpu_times, steal_share, write_section

from drillsweep.checks import DETERMINED
from drillsweep.numerics.layout import M_STEPS
from drillsweep.outputs import LABEL_NAMES

ROOT = Path(__file__).resolve().parent.parent
MODELS = ("original", "improved")
TARGET_S = 120.0  # the speed issue's target for both maps with the label check
WORKERS = 2  # conf/parallel/local.yaml


# the phases of a sweep's summary line (sweep.SweepSummary): the first runs, then the check's
PHASES = (("first runs", None), ("kick changed", "check-kick"), ("dt/2", "check-half-step"))
_COST = (
    r"(\d+) points computed \((?:[^()]*?, )?[0-9.e+]+ steps in ([0-9.]+) s"
    r"(?:, (\d+)% of the workers' time in the kernel)?\)"
)


def _phases(log: Path, runs: Path, model: str) -> dict:
    """Points, steps, wall and kernel share of each phase of the model's sweep."""
    lines = [text for text in log.read_text().splitlines() if "points computed" in text]
    if not lines:
        raise RuntimeError(f"no summary line in {log}: the sweep did not finish")
    line = lines[-1]
    parts = line.split("; label check, ")
    found = {}
    for part in parts:
        name = "first runs"
        for candidate, _ in PHASES[1:]:
            if part.startswith(candidate + ":"):
                name = candidate
        match = re.search(_COST, part)
        if match is None:
            continue
        points, wall, share = match.groups()
        found[name] = {
            "points": int(points),
            "wall_seconds": float(wall),
            "kernel_share_of_worker_time": None if share is None else int(share) / 100,
        }
    for name, folder in PHASES:
        where = runs if folder is None else runs / folder
        tiles = sorted(where.glob(f"{model}-*/tile-*.npz"))
        if name in found:
            found[name]["steps"] = int(sum(np.load(t)["metrics"][:, M_STEPS].sum() for t in tiles))
    return found


def run() -> dict:
    floor_ns = {model: floor_ns_per_step(model) for model in MODELS}
    with tempfile.TemporaryDirectory() as tmp:
        command = [
            sys.executable,
            "-m",
            "drillsweep",
            "-m",
            "+experiment=fig5",
            "model=" + ",".join(MODELS),
            f"output.path={tmp}/fig5_${{model.name}}.nc",
            f"output.run_dir={tmp}/runs",
            "parallel.progress=false",
            f"hydra.sweep.dir={tmp}/hydra",
        ]
        cpu_before = cpu_times()
        start = time.perf_counter()
        subprocess.run(command, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
        wall = time.perf_counter() - start
        steal = steal_share(cpu_before, cpu_times())
        results = {
            "command": "python -m drillsweep -m +experiment=fig5 model=original,improved",
            "grid_points_per_model": None,
            "dt_s": None,
            "wall_seconds": wall,
            "target_seconds": TARGET_S,
            "cpu_steal_share": steal,
            "models": {},
        }
        for model in MODELS:
            with xr.open_dataset(f"{tmp}/fig5_{model}.nc") as new:
                results["grid_points_per_model"] = int(new.label.size)
                results["dt_s"] = float(new.attrs["solver_dt"])
                entry = {"mean_steps_per_point": float(new.steps.mean())}
                # which share of the first runs' steps each label takes (their time, to
                # the label's ns per step: kernel.time_share_by_label)
                steps, labels = new.steps.values.ravel(), new.label.values.ravel()
                entry["first_runs_steps_share_by_label"] = {
                    name: float(steps[labels == code].sum() / steps.sum())
                    for code, name in enumerate(LABEL_NAMES)
                }
                log = Path(f"{tmp}/fig5_{model}.log")
                entry["phases"] = _phases(log, Path(f"{tmp}/runs"), model)
                committed = ROOT / "results" / "paper" / f"fig5_{model}.nc"
                if committed.exists():
                    with xr.open_dataset(committed) as old:
                        differ = old.label.values != new.label.values
                        entry["cells_differing_from_committed_map"] = int(differ.sum())
                        # where the committed map's check decides the label, rounding (another
                        # host, compiler or kernel) must not move it: the figure to hold at 0
                        decided = old.determined.values == DETERMINED
                        entry["determined_cells_differing_from_committed_map"] = int(
                            (differ & decided).sum()
                        )
                results["models"][model] = entry
    points = results["grid_points_per_model"] * len(MODELS)
    results["points_per_second"] = points / wall
    steps_ns = sum(results["models"][m]["mean_steps_per_point"] * floor_ns[m] for m in MODELS)
    limit = results["grid_points_per_model"] * steps_ns * 1e-9 / WORKERS
    results["floor_ns_per_step"] = floor_ns
    results["floor_limit_seconds"] = limit
    results["wall_over_floor_limit"] = wall / limit
    all_steps = sum(
        phase["steps"] * floor_ns[m]
        for m in MODELS
        for phase in results["models"][m]["phases"].values()
    )
    results["floor_limit_all_steps_seconds"] = all_steps * 1e-9 / WORKERS
    results["wall_over_floor_limit_all_steps"] = wall / results["floor_limit_all_steps_seconds"]
    return results


def main() -> None:
    results = run()
    print(
        f"Fig. 5, both models, {results['grid_points_per_model']} points each at "
        f"dt = {results['dt_s'] * 1e3:g} ms: {results['wall_seconds']:.0f} s wall "
        f"({results['points_per_second']:.0f} points/s; target < {TARGET_S:.0f} s)"
    )
    print(
        f"  floor-based limit of the maps' first runs: {results['floor_limit_seconds']:.0f} s "
        f"(floor {results['floor_ns_per_step']['original']:.0f} and "
        f"{results['floor_ns_per_step']['improved']:.0f} ns per step); wall / limit "
        f"{results['wall_over_floor_limit']:.1f}"
    )
    print(
        f"  floor-based limit of every step of the command (first runs and label check): "
        f"{results['floor_limit_all_steps_seconds']:.0f} s; wall / limit "
        f"{results['wall_over_floor_limit_all_steps']:.1f}"
    )
    if results["cpu_steal_share"] is not None:
        print(f"  CPU steal by the host during the run: {results['cpu_steal_share']:.0%}")
    for model, entry in results["models"].items():
        differing = entry.get("cells_differing_from_committed_map", "n/a")
        decided = entry.get("determined_cells_differing_from_committed_map", "n/a")
        print(
            f"  {model}: {entry['mean_steps_per_point']:.0f} steps per point, "
            f"{differing} cells differ from results/paper/fig5_{model}.nc "
            f"({decided} of them determined there)"
        )
        by_label = entry["first_runs_steps_share_by_label"]
        shares = ", ".join(f"{name} {share:.0%}" for name, share in by_label.items())
        print(f"    share of the first runs' steps by label: {shares}")
        for name, phase in entry["phases"].items():
            share = phase["kernel_share_of_worker_time"]
            print(
                f"    {name:12s} {phase['points']:6d} points {phase['steps']:.3g} steps "
                f"{phase['wall_seconds']:6.1f} s"
                + ("" if share is None else f", {share:.0%} of the workers' time in the kernel")
            )
    if len(sys.argv) > 1:
        write_section(sys.argv[1], "headline", results)


if __name__ == "__main__":
    main()
