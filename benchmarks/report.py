"""Shared by the benchmarks: timing, and one section of ``results/bench.json`` per benchmark."""

import json
import math
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def cpu_times():
    """Aggregate CPU times from /proc/stat (user .. steal), or None where there are none."""
    try:
        fields = Path("/proc/stat").read_text().split("\n", 1)[0].split()
    except OSError:
        return None
    return [float(x) for x in fields[1:9]]


def steal_share(before, after) -> float | None:
    """The share of CPU time the host took for other guests ("steal") between two
    ``cpu_times`` readings, or None where there are none."""
    if before is None or after is None:
        return None
    spent = [b - a for a, b in zip(before, after, strict=True)]
    return spent[7] / sum(spent) if sum(spent) > 0 else None


def best_of(function, repeats: int) -> float:
    """Shortest wall time of ``repeats`` calls of ``function`` [s]: the least disturbed run."""
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def write_section(path: str | Path, name: str, results: dict, *, fresh: bool = False) -> None:
    """Store ``results`` under ``name`` in the JSON file ``path`` (started anew if ``fresh``).

    The file is replaced whole (written beside it, then renamed), so that a benchmark
    stopped while writing leaves the sections before it as they were.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {} if fresh or not path.exists() else json.loads(path.read_text())
    data[name] = results
    partial = path.with_name(path.name + ".partial")
    partial.write_text(json.dumps(data, indent=2))
    partial.replace(path)


def timed_sweep(tmp: str, name: str, *overrides: str) -> float:
    """Wall seconds of one ``python -m drillsweep -m`` run in a fresh process.

    Its maps go to ``tmp/<name>_<model>.nc`` and its tiles to ``tmp/runs-<name>``, so
    that every call starts from no saved tiles unless it names another's folder.
    """
    import subprocess
    import sys

    command = [
        sys.executable, "-m", "drillsweep", "-m", *overrides,
        f"output.path={tmp}/{name}_${{model.name}}.nc",
        f"output.run_dir={tmp}/runs-{name}",
        "parallel.progress=false",
        f"hydra.sweep.dir={tmp}/hydra-{name}",
    ]  # fmt: skip
    start = time.perf_counter()
    subprocess.run(command, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - start
