"""Seconds to compile the kernel of the default configuration, and to load it once cached.

Each figure is one fresh Python process with its own, empty numba cache directory (the
first run on a fresh clone), then a second process on the same, now filled, directory
(every later run): the time from ``import drillsweep`` to a kernel ready to run, for
the default configuration of each law (linear acceleration, the surface formulation,
no coarse steps). ``make bench`` stores them in the ``compile`` section of
``results/bench.json``.

``--baseline DIR`` times a second checkout of drillsweep (``git worktree add DIR REV``)
in the same run, its probes alternating with this tree's, ``--rounds`` times each, and
reports the ratio of the medians: the host's speed changes by several times between
hosts and by tens of percent within minutes on one, so only a ratio measured in one run
says what a change of the code did.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from report import ROOT, write_section

from drillsweep.sweep import compute_host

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


def _probe(tree: Path, model: str, cache: str) -> dict:
    env = {**os.environ, "NUMBA_CACHE_DIR": cache, "PYTHONPATH": str(tree)}
    out = subprocess.run(
        [sys.executable, "-c", PROBE, model],
        env=env,
        capture_output=True,
        text=True,
        check=True,
        cwd=tree,
    )
    return json.loads(out.stdout.strip().splitlines()[-1])


def _first_and_later(tree: Path, model: str) -> tuple[dict, dict]:
    with tempfile.TemporaryDirectory(prefix="numba-cache-") as cache:
        first = _probe(tree, model, cache)
        later = _probe(tree, model, cache)
    if not first["compiled"] or later["compiled"]:
        raise RuntimeError(f"{tree} {model}: the cache did not behave ({first}, {later})")
    return first, later


def run(baseline: Path | None = None, rounds: int = 1) -> dict:
    trees = {"this": ROOT} if baseline is None else {"this": ROOT, "baseline": baseline}
    results = {"host": compute_host(), "rounds": rounds}
    for model in ("improved", "original"):
        times = {name: [] for name in trees}
        loads, imports = [], []
        for _ in range(rounds):
            for name, tree in trees.items():  # alternating, so that both see the same host
                first, later = _first_and_later(tree, model)
                times[name].append(first["kernel_s"])
                if name == "this":
                    loads.append(later["kernel_s"])
                    imports.append(later["import_s"])
        figures = {
            "first_run_compile_s": round(statistics.median(times["this"]), 2),
            "cached_load_s": round(statistics.median(loads), 3),
            "import_s": round(statistics.median(imports), 2),
        }
        if baseline is not None:
            figures["baseline_first_run_compile_s"] = round(statistics.median(times["baseline"]), 2)
            figures["ratio_to_baseline"] = round(
                statistics.median(times["this"]) / statistics.median(times["baseline"]), 3
            )
        results[model] = figures
    if baseline is not None:
        results["baseline"] = subprocess.run(
            ["git", "-C", str(baseline), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
        ).stdout.strip()
    return results


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("output", nargs="?", help="results/bench.json to store the section in")
    parser.add_argument("--baseline", type=Path, help="a checkout of the code to compare with")
    parser.add_argument("--rounds", type=int, default=1, help="probes per tree and law")
    args = parser.parse_args()
    results = run(args.baseline, args.rounds)
    for model in ("improved", "original"):
        figures = results[model]
        line = (
            f"{model:9s} kernel: compiled in {figures['first_run_compile_s']:.1f} s on a first "
            f"run, loaded in {figures['cached_load_s']:.2f} s from the cache"
        )
        if "ratio_to_baseline" in figures:
            line += (
                f"; the baseline {figures['baseline_first_run_compile_s']:.1f} s "
                f"(ratio {figures['ratio_to_baseline']:.2f})"
            )
        print(line)
    if args.output:
        write_section(args.output, "compile", results)
