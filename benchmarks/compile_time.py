"""Seconds to compile the kernel of the default configuration, and to load it once cached.

Each figure is one fresh Python process with its own, empty numba cache directory (the
first run on a fresh clone), then a second process on the same, now filled, directory
(every later run): the time from ``import drillsweep`` to a kernel ready to run, for
the default configuration (improved law, linear acceleration, delay) and the original
law. ``make bench`` stores them in the ``compile`` section of ``results/bench.json``.
"""

import json
import os
import subprocess
import sys
import tempfile

from report import write_section

PROBE = """
import json, sys, time
start = time.perf_counter()
from drillsweep.laws import make_law
from drillsweep.solver import Simulator
simulator = Simulator(law=make_law(sys.argv[1]))
imported = time.perf_counter()
compiled = simulator.compile()
ready = time.perf_counter()
print(json.dumps({"import_s": imported - start, "kernel_s": ready - imported,
                  "compiled": compiled}))
"""


def _probe(model: str, cache: str) -> dict:
    env = {**os.environ, "NUMBA_CACHE_DIR": cache}
    out = subprocess.run(
        [sys.executable, "-c", PROBE, model], env=env, capture_output=True, text=True, check=True
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def run() -> dict:
    results = {}
    for model in ("improved", "original"):
        with tempfile.TemporaryDirectory(prefix="numba-cache-") as cache:
            first = _probe(model, cache)
            later = _probe(model, cache)
        if not first["compiled"] or later["compiled"]:
            raise RuntimeError(f"{model}: the cache did not behave ({first}, {later})")
        results[model] = {
            "first_run_compile_s": round(first["kernel_s"], 2),
            "cached_load_s": round(later["kernel_s"], 3),
            "import_s": round(later["import_s"], 2),
        }
    return results


if __name__ == "__main__":
    results = run()
    for model, figures in results.items():
        print(
            f"{model:9s} kernel: compiled in {figures['first_run_compile_s']:.1f} s on a first "
            f"run, loaded in {figures['cached_load_s']:.2f} s from the cache"
        )
    if len(sys.argv) > 1:
        write_section(sys.argv[1], "compile", results)
