"""Shared by the benchmarks: timing, and one section of ``results/bench.json`` per benchmark."""

import json
import math
import time
from pathlib import Path


def best_of(function, repeats: int) -> float:
    """Shortest wall time of ``repeats`` calls of ``function`` [s]: the least disturbed run."""
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        function()
        best = min(best, time.perf_counter() - start)
    return best


def write_section(path: str | Path, name: str, results: dict, *, fresh: bool = False) -> None:
    """Store ``results`` under ``name`` in the JSON file ``path`` (started anew if ``fresh``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = {} if fresh or not path.exists() else json.loads(path.read_text())
    data[name] = results
    path.write_text(json.dumps(data, indent=2))
