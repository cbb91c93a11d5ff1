"""The kernel's cache: one entry per configuration, keyed by its parts and their sources.

The key must change with every source the compiled code comes from, never with what
only the labels read, and a second process must load the kernel, not compile it.
numba's internals the cache relies on are checked by name, so that a numba release
that changes them fails here, loudly, instead of compiling every kernel in every run.
"""

import os
import subprocess
import sys

import pytest
from numba.core.caching import FunctionCache

from drillsweep.laws import ImprovedLaw, OriginalLaw
from drillsweep.numerics import cache, kernel
from drillsweep.solver import Simulator


def test_each_configuration_has_a_kernel_of_its_own_with_its_own_key():
    keys = set()
    for law in (OriginalLaw(), ImprovedLaw(), ImprovedLaw(sawtooth="unity")):
        for integrator in kernel.INTEGRATORS:
            for formulation in kernel.FORMULATIONS:
                dispatcher = kernel.kernel_for(law.parts, integrator, formulation, law.kernel_key())
                keys.add(cache.cache_key(dispatcher))
    assert len(keys) == 3 * len(kernel.INTEGRATORS) * len(kernel.FORMULATIONS)

    assert all(key.endswith(cache.parts_digest(OriginalLaw().parts)) for key in keys if
               key.startswith("original/"))  # fmt: skip


def test_the_digest_follows_every_source_of_the_compiled_code(tmp_path):
    copies = []
    for path in cache.DIGESTED_FILES:
        copy = tmp_path / path.parent.name / path.name
        copy.parent.mkdir(exist_ok=True)
        copy.write_bytes(path.read_bytes())
        copies.append(copy)
    assert cache.digest_files(copies) == cache.PACKAGE_DIGEST
    for copy in copies:  # one byte more in any source: another digest
        original = copy.read_bytes()
        copy.write_bytes(original + b"\n")
        assert cache.digest_files(copies) != cache.PACKAGE_DIGEST, copy.name
        copy.write_bytes(original)


def test_the_digest_covers_the_numerics_and_not_the_label_rules():
    names = {f"{path.parent.name}/{path.name}" for path in cache.DIGESTED_FILES}
    assert {"numerics/kernel.py", "numerics/steps.py", "numerics/jit.py", "laws/base.py"} <= names
    assert "drillsweep/outputs.py" in names
    assert "drillsweep/labels.py" not in names


def test_numbas_internals_that_the_cache_uses_are_there():
    cache.check_private_api()  # the installed numba: no error


def test_a_change_of_numbas_internals_fails_loudly(monkeypatch):
    monkeypatch.setattr(cache, "PRIVATE_API", (*cache.PRIVATE_API, (FunctionCache, "_gone")))
    with pytest.raises(RuntimeError, match="FunctionCache._gone"):
        cache.check_private_api()
    monkeypatch.undo()
    monkeypatch.setattr(FunctionCache, "_index_key", lambda self, signature: None)
    with pytest.raises(RuntimeError, match="_index_key"):
        cache.check_private_api()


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
    from drillsweep.numerics.jit import from_python
    from drillsweep.numerics.layout import N_PAR
    from drillsweep.outputs import N_METRICS
    from_python(delay.hermite)(0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
    from_python(delay._hermite_slope)(0.1, 0.2, 0.3, 0.4, 0.5, 0.6)
    par, history = np.ones(N_PAR), np.ones(11)
    from_python(statistics.window_statistics)(par, 5, 10, history, history, history,
        history, np.zeros(11, np.int8), 1.0, np.ones(11), np.zeros(N_METRICS))
from drillsweep import simulate_point
for model in ("original", "improved"):
    for depth_of_cut in ("delay", "surface"):
        _, metrics = simulate_point(2.934, 1.099, model, depth_of_cut=depth_of_cut,
                                    duration=20.0, window=10.0, early_stop=False)
        print(repr(metrics))
"""


@pytest.mark.slow  # four kernels compiled twice, from empty caches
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


def test_a_piece_refuses_a_call_from_python_and_its_twin_takes_it():
    from drillsweep.numerics import surface
    from drillsweep.numerics.jit import from_python

    with pytest.raises(TypeError, match="from_python"):
        surface.wrap(7, 5)  # a piece has no Python wrapper: refused, not a crash
    assert from_python(surface.wrap)(7, 5) == 2


_ONE_KERNEL = """
import sys
from drillsweep import simulate
run = simulate(7.336, 0.6416, "original", depth_of_cut="delay", integrator=sys.argv[1],
               duration=2.0, window=1.0)
print(run.sizes["time"], float(run.rotation_speed[-1]))
"""

_BOTH_KERNELS = """
from drillsweep import simulate
for integrator in ("linear_acceleration", "rk4"):
    run = simulate(7.336, 0.6416, "original", depth_of_cut="delay", integrator=integrator,
                   duration=2.0, window=1.0)
    print(run.sizes["time"], float(run.rotation_speed[-1]))
"""


def test_kernels_compiled_in_two_processes_load_together_into_a_third(tmp_path):
    # each kernel's code holds its pieces under names of their own: two kernels compiled
    # in two processes, then loaded from the cache by one, must each run their own code
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}

    def python(*args):
        # a kernel linked to another's pieces may run one step, or never end: a bound
        done = subprocess.run([sys.executable, "-c", *args], env=env, capture_output=True,
                              text=True, timeout=120)  # fmt: skip
        assert done.returncode == 0, done.stderr
        return done.stdout.split("\n")

    alone = [python(_ONE_KERNEL, method)[0] for method in ("linear_acceleration", "rk4")]
    together = python(_BOTH_KERNELS)[:2]
    assert together == alone
    assert all(line.startswith("2001 ") for line in together)  # every step of the run
