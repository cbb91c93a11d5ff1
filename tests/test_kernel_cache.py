"""The kernel's cache: one entry per configuration, keyed by its parts and their sources.

The key must change with every source the compiled code comes from, never with what
only the labels read, and a second process must load the kernel, not compile it.
"""

import os
import subprocess
import sys

from drillsweep import sweep
from drillsweep.laws import ImprovedLaw, OriginalLaw
from drillsweep.numerics import kernel
from drillsweep.solver import Simulator


def test_each_configuration_has_a_kernel_of_its_own_with_its_own_key():
    keys = set()
    for law in (OriginalLaw(), ImprovedLaw(), ImprovedLaw(sawtooth="unity")):
        for integrator in kernel.INTEGRATORS:
            for formulation in kernel.FORMULATIONS:
                dispatcher = kernel.kernel_for(law.parts, integrator, formulation, law.kernel_key())
                keys.add(dispatcher._cache._key)
    assert len(keys) == 3 * len(kernel.INTEGRATORS) * len(kernel.FORMULATIONS)

    assert all(key.endswith(kernel._parts_digest(OriginalLaw().parts)) for key in keys if
               key.startswith("original/"))  # fmt: skip


def test_the_digest_follows_every_source_of_the_compiled_code(tmp_path):
    sources = sorted(kernel._DIGESTED)
    copies = []
    for path in sources:
        copy = tmp_path / path.parent.name / path.name
        copy.parent.mkdir(exist_ok=True)
        copy.write_bytes(path.read_bytes())
        copies.append(copy)
    assert kernel._digest(copies) == kernel.PACKAGE_DIGEST
    for copy in copies:  # one byte more in any source: another digest
        original = copy.read_bytes()
        copy.write_bytes(original + b"\n")
        assert kernel._digest(copies) != kernel.PACKAGE_DIGEST, copy.name
        copy.write_bytes(original)


def test_the_label_rules_are_not_part_of_the_numerics_digest():
    root = sweep.Path(sweep.__file__).parent
    covered = {p.resolve() for pattern in sweep.NUMERICS_SOURCES for p in root.glob(pattern)}
    assert (root / "labels.py").resolve() not in covered
    assert (root / "numerics" / "kernel.py").resolve() in covered


def test_a_second_process_loads_the_kernel_instead_of_compiling_it(tmp_path):
    probe = (
        "from drillsweep.solver import Simulator; "
        "print('compiled' if Simulator().compile() else 'loaded')"
    )
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    first, second = (
        subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True)
        for _ in range(2)
    )
    assert first.stdout.strip() == "compiled", first.stderr
    assert second.stdout.strip() == "loaded", second.stderr
    assert Simulator().run(6.0, 1.0).label == 0


_ORDER_PROBE = """
import sys
if sys.argv[1] == "helpers-first":  # compile the helpers on their own, before the kernel
    import numpy as np
    from drillsweep.numerics import delay, statistics
    from drillsweep.numerics.layout import N_PAR
    from drillsweep.outputs import N_METRICS
    delay.hermite(0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
    delay._hermite_slope(0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
    par, history = np.ones(N_PAR), np.ones(11)
    statistics.window_statistics(par, 5, 10, history, history, history, history,
                                 np.zeros(11, np.int8), 1.0, np.zeros(N_METRICS))
from drillsweep import simulate_point
for model in ("original", "improved"):
    for depth_of_cut in ("delay", "surface"):
        _, metrics = simulate_point(2.934, 1.099, model, depth_of_cut=depth_of_cut,
                                    duration=20.0, window=10.0, early_stop=False)
        print(repr(metrics))
"""


def test_results_do_not_depend_on_the_order_in_which_functions_were_compiled(tmp_path):
    # two processes with empty caches: one compiles the helpers that the kernel calls on
    # their own first (as a test of a part would), the other does not; the kernel must
    # give the same numbers to the bit, in an oscillating run where rounding shows
    outputs = []
    for order in ("helpers-first", "kernel-only"):
        env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / order)}
        done = subprocess.run([sys.executable, "-c", _ORDER_PROBE, order], env=env,
                              capture_output=True, text=True, timeout=600)  # fmt: skip
        assert done.returncode == 0, done.stderr
        outputs.append(done.stdout)
    assert outputs[0] == outputs[1]
