"""How every compiled function of the numerics is compiled: one set of flags, two kinds.

* ``part``: a piece of the step loop, compiled on its own (typed and lowered once per
  signature) and marked ``alwaysinline`` for LLVM (numba's ``forceinline``), so that it
  is inlined into the kernel when LLVM optimises the kernel's module. The step loop
  then runs as one function, as fast as with numba's own inlining of the Python IR
  (``inline="always"``), which copies and retypes the callee's whole IR at every call
  site and took two thirds of the kernel's compile time (docs/performance.md).
* ``leaf``: a piece of a few lines that calls no other piece, inlined by numba into the
  Python IR of each piece that calls it (``inline="always"``), where copying it costs
  less than the fixed cost of compiling it on its own (a tenth of a second each: its own
  pipeline, module and optimisation). It is compiled with the flags of its caller.
* ``cold``: a piece that runs once per run or at rare events (the start of a run, a
  contact switch, the end of a check interval, the window statistics), compiled on its
  own and called, not inlined, so that the kernel's own code stays small.

Both state every flag, so that a function compiles to the same code whether the kernel
or a test compiles it first (numba lets a callee inherit the flags its first caller did
not set): numpy's error model (no exceptions on division), no reference-counted runtime
(``_nrt=False``: the kernel allocates nothing, and with the runtime every array handed
to a piece costs atomic reference-count updates; a flag of numba's ``jit`` outside its
documented API, checked by ``tests/test_kernel_cache.py``), and the one fast-math
licence ``contract`` (LLVM may fuse a multiplication and an addition into one
instruction with a single rounding; it changes results by rounding only).

Pieces get neither a CPython nor a C wrapper: they are only called from compiled code,
and the wrappers took a quarter of the kernel's compile time. A test that calls a piece
from Python calls its twin (``from_python``): the same function with the same flags,
compiled on its own.
"""

import hashlib
import itertools
import secrets

import numpy as np
from numba import njit
from numba.core.registry import CPUDispatcher

CONTRACT = {"contract"}
# constant arguments of a piece: a literal False, True or 0 has a type of its own in
# numba (Literal[bool](False), ...), and a piece called with one is compiled once for it
# and once more for the variables it is called with elsewhere; these have the types of
# those variables
NO, YES, FIRST = np.bool_(False), np.bool_(True), np.int64(0)
FLAGS = {"error_model": "numpy", "_nrt": False, "fastmath": CONTRACT}


PIECE = {"no_cpython_wrapper": True, "no_cfunc_wrapper": True, **FLAGS}


class Piece(CPUDispatcher):
    """A compiled function without a Python wrapper: calling one from Python would end
    the interpreter, so it refuses the call instead."""

    def __call__(self, *args, **kwargs):
        raise TypeError(
            f"{self.py_func.__qualname__} is a piece of the kernel, callable from compiled "
            "code only: call drillsweep.numerics.jit.from_python(piece) instead"
        )


# A closure's symbol in the compiled code is named by its qualified name and a counter
# numba starts afresh in every process, so two kernels compiled in two processes hold
# different code under the same name, and a process that loads both from the cache links
# the second to the first's (a run of one step, or one that never ends). Each closure
# made here is named apart: by a token of this process and a count.
_PROCESS_TOKEN = secrets.token_hex(6)
_CLOSURES = itertools.count()


def _named_apart(function):
    if "<locals>" in function.__qualname__:
        function.__qualname__ += f"_{_PROCESS_TOKEN}_{next(_CLOSURES)}"
    return function


def _piece(dispatcher):
    dispatcher.__class__ = Piece
    return dispatcher


def part(function=None):
    """Compile ``function`` as a piece of the step loop, inlined by LLVM."""

    def decorate(f):
        return _piece(njit(forceinline=True, **PIECE)(_named_apart(f)))

    return decorate if function is None else decorate(function)


def leaf(function=None):
    """Compile ``function`` as a small piece, inlined into its callers' Python IR."""

    def decorate(f):
        return _piece(njit(inline="always", **PIECE)(f))

    return decorate if function is None else decorate(function)


def cold(function=None):
    """Compile ``function`` as a piece called (not inlined) from the step loop."""

    def decorate(f):
        return _piece(njit(**PIECE)(_named_apart(f)))

    return decorate if function is None else decorate(function)


_TWINS: dict = {}


def from_python(piece):
    """The twin of a piece that Python can call: its function, its flags."""
    if piece not in _TWINS:
        _TWINS[piece] = njit(**FLAGS)(piece.py_func)
    return _TWINS[piece]


def kernel(function, key: str):
    """Compile the kernel itself: the same flags, callable from Python, its symbol named
    by ``key`` (its cache key: the same name for the same code in every process)."""
    digest = hashlib.sha256(key.encode()).hexdigest()[:16]
    function.__qualname__ = f"{function.__qualname__}_{digest}"
    return njit(**FLAGS)(function)
