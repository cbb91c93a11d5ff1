"""What runs in a worker: one tile's simulations (``run_tile``) or the stick band's stage
on one tile (``stage_tile``), each handed back as a ``storage.TileResult``, and the
identity of the processor and compiler that computed it (``compute_host``)."""

import hashlib

import numpy as np

from ..irregular import run_cells
from ..solver import Simulator
from ..storage import TileResult
from .physics import Physics


def compute_host() -> str:
    """The processor the kernel is compiled for in this process, and the compiler.

    The kernel lets the compiler fuse multiplications and additions (docs/model.md),
    and which it fuses depends on both: results computed by two of them agree to
    rounding, not bit for bit. Each tile records it, and the map lists every one.
    """
    import llvmlite
    import numba
    from numba.core.registry import cpu_target

    # what numba compiles for (and keys its own cache by): the target triple, the CPU's
    # name and its features; a virtual machine can hide features (FMA, AVX-512) behind
    # the same name, so a digest of them is part of the host
    triple, cpu, features = cpu_target.target_context.codegen().magic_tuple()
    digest = hashlib.sha256(features.encode()).hexdigest()[:8]
    return (
        f"{cpu} {triple} features {digest}, numba {numba.__version__} "
        f"(llvmlite {llvmlite.__version__})"
    )


def run_tile(physics: Physics, omega0: np.ndarray, nu: np.ndarray, indices: np.ndarray):
    """Simulate the points (ω0, ν) of one tile, whose flat indices in the grid are
    ``indices``.

    Returns its ``TileResult``. Runs in a worker process. A
    numerical failure is a point's status, never an exception; the labels are decided
    from the metrics when the map is built. ``seconds`` is the time spent inside the
    compiled kernel, for the share of time the sweep spends outside it; ``host`` is the
    worker's ``compute_host()``.
    """
    simulator = Simulator(physics.drillstring, physics.law, physics.solver)
    statuses, metrics = simulator.run_many(omega0, nu)
    return TileResult(indices, statuses, metrics, simulator.kernel_seconds, compute_host())


def stage_tile(physics: Physics, omega0, nu, indices, *, options, first_labels, examine):
    """The stick band's stage (``irregular.run_cells``) on one tile, as ``run_tile``'s
    ``TileResult`` whose values are the stage's fields (n, N_STAGE); ``first_labels``
    and ``examine`` are the grid's (flat)."""
    statuses, values, seconds = run_cells(
        physics, options, omega0, nu, first_labels[indices], examine[indices]
    )
    return TileResult(indices, statuses, values, seconds, compute_host())


def prepare_kernel(physics: Physics, announce=None) -> float:
    """Load or compile the kernel once here, before the workers start.

    The workers then load it from numba's cache instead of each compiling the same
    code at once. Returns the seconds it took.
    """
    simulator = Simulator(physics.drillstring, physics.law, physics.solver)
    simulator.compile(announce)
    return simulator.compile_seconds
