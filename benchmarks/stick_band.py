"""The stick band's stage: what the headline costs with it, against without, in one run.

Runs the headline command (``python -m drillsweep -m +experiment=fig5
model=original,improved``, both Fig. 5 maps with the label check) in a subprocess from
empty run directories, once as it is and once with ``statistics.enabled=true``, and
records both wall times, their ratio, the cells of each motion, the stage's wall time
and its cost per irregular cell in seconds of a core (the extra wall time × the workers
÷ the irregular cells), and the steal share of each run (the machines are virtual).
"""

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import xarray as xr
from report import cpu_times, steal_share, write_section

from drillsweep.irregular import MOTION_NAMES
from drillsweep.sweep import compute_host

ROOT = Path(__file__).resolve().parent.parent
MODELS = ("original", "improved")
WORKERS = 2  # conf/parallel/local.yaml


def _headline(tmp: str, *extra: str) -> tuple[float, float | None]:
    command = [
        sys.executable, "-m", "drillsweep", "-m", "+experiment=fig5",
        "model=" + ",".join(MODELS), f"output.path={tmp}/fig5_${{model.name}}.nc",
        f"output.run_dir={tmp}/runs", "parallel.progress=false", f"hydra.sweep.dir={tmp}/hydra",
        *extra,
    ]  # fmt: skip
    before = cpu_times()
    start = time.perf_counter()
    subprocess.run(command, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start, steal_share(before, cpu_times())


def run() -> dict:
    with tempfile.TemporaryDirectory() as plain, tempfile.TemporaryDirectory() as staged:
        wall, steal = _headline(plain)
        wall_stage, steal_stage = _headline(staged, "statistics.enabled=true")
        motions = {}
        for model in MODELS:
            with xr.open_dataset(f"{staged}/fig5_{model}.nc") as ds:
                codes = ds.motion.values
                motions[model] = {
                    name: int((codes == k).sum()) for k, name in enumerate(MOTION_NAMES)
                }
    irregular = sum(m["irregular"] for m in motions.values())
    return {
        "command": "python -m drillsweep -m +experiment=fig5 model=original,improved "
        "[statistics.enabled=true]",
        "wall_seconds_without_stage": wall,
        "wall_seconds_with_stage": wall_stage,
        "ratio": wall_stage / wall,
        "cpu_steal_share": [steal, steal_stage],
        "motion_cells": motions,
        "stage_core_seconds_per_irregular_cell": (wall_stage - wall) * WORKERS / max(irregular, 1),
        "target_ratio": 1.5,
        "compute_host": compute_host(),
    }


def main() -> None:
    results = run()
    print(
        f"headline: {results['wall_seconds_without_stage']:.0f} s without the stick band's "
        f"stage, {results['wall_seconds_with_stage']:.0f} s with it "
        f"({results['ratio']:.2f}x; {results['stage_core_seconds_per_irregular_cell']:.2f} "
        "core-s per irregular cell)"
    )
    write_section(sys.argv[1] if len(sys.argv) > 1 else "results/bench.json", "stick_band", results)


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
