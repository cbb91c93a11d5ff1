"""The kernel's place in numba's on-disk cache, and the one digest of the numerics.

numba keys its cache of a closure by a pickle of the closed-over values, which for
compiled functions holds a fresh identifier in every process, so a closure would be
compiled anew in every process. The kernel's cache entry is keyed instead by the names
of its parts and a digest of the sources of the numerics, the laws, the table of
outputs and the modules that pack the kernel's inputs (``solver.py``, ``parameters.py``,
``plane.py``) (``KeyedCache``, ``PACKAGE_DIGEST``), so that it is found again by every process
on the machine, and never found after a change of any of those sources. The digest is
taken when this module is imported, with the parts: a law's layout constants are frozen
into the compiled code, so code compiled from one version of the sources must never be
filed under the key of another. The same digest is the sweep's record of which numerics
computed a map (``sweep.py``).

This module is the one place that relies on numba's internals outside its documented
API: the dispatcher's ``_cache`` attribute and the ``_index_key`` method of its
``FunctionCache``, the cache's ``load_overload``, the target context's
``insert_user_function``, the dispatcher's ``add_overload`` and ``overloads``, and the
global compiler lock (``PRIVATE_API`` lists them; ``check_private_api`` fails loudly,
and ``tests/test_kernel_cache.py`` with it, if a numba release changes one of them).
"""

import hashlib
import inspect
import sys
import time
from pathlib import Path

from numba.core.caching import FunctionCache
from numba.core.compiler_lock import global_compiler_lock
from numba.core.dispatcher import Dispatcher

# (object, attribute) pairs of numba's that this module uses beyond its documented API
PRIVATE_API = (
    (FunctionCache, "_index_key"),
    (FunctionCache, "load_overload"),
    (Dispatcher, "add_overload"),
    (Dispatcher, "typeof_pyval"),
    (Dispatcher, "compile"),
)


def check_private_api() -> None:
    """Raise RuntimeError naming what is missing if numba's internals this module uses
    changed (the names, and the arguments of the index key it overrides)."""
    import numba

    missing = [f"{owner.__name__}.{name}" for owner, name in PRIVATE_API if not hasattr(owner, name)]  # fmt: skip  # noqa: E501
    if not missing:
        parameters = list(inspect.signature(FunctionCache._index_key).parameters)
        if parameters != ["self", "sig", "codegen"]:
            missing.append(f"FunctionCache._index_key(self, sig, codegen), not {parameters}")
    if missing:
        raise RuntimeError(
            f"numba {numba.__version__} changed internals the kernel cache relies on "
            f"(drillsweep/numerics/cache.py): {', '.join(missing)}"
        )


class KeyedCache(FunctionCache):
    """numba's cache of compiled functions, with an index key of our choosing."""

    def __init__(self, py_func, key: str):
        super().__init__(py_func)
        self._key = key

    def _index_key(self, sig, codegen):
        return (sig, codegen.magic_tuple(), self._key)


def attach(dispatcher, key: str):
    """File ``dispatcher``'s compiled code in numba's cache under ``key``."""
    dispatcher._cache = KeyedCache(dispatcher.py_func, key)
    return dispatcher


def cache_key(dispatcher) -> str:
    """The key a dispatcher's code is filed under (``attach``)."""
    return dispatcher._cache._key


def digest_files(paths) -> str:
    """SHA-256 of the files, each named by its folder and name, in that order."""
    digest = hashlib.sha256()
    for path in sorted(paths, key=lambda p: (p.parent.name, p.name)):
        digest.update(f"{path.parent.name}/{path.name}".encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


_PACKAGE = Path(__file__).resolve().parent.parent
DIGESTED_FILES = sorted(
    {
        *_PACKAGE.glob("numerics/*.py"),
        *_PACKAGE.glob("laws/*.py"),
        # the kernel's inputs: packed by the solver, from the drill string and the plane
        *(_PACKAGE / name for name in ("outputs.py", "solver.py", "parameters.py", "plane.py")),
    }
)
# taken once, as this module is imported with the parts it assembles: the digest of the
# code this process compiles. Read again when a kernel is built, an edit of the sources
# in between would file this process's code under the key of the edited one
PACKAGE_DIGEST = digest_files(DIGESTED_FILES)
_DIGESTED = {path.resolve() for path in DIGESTED_FILES}
_MODULE_DIGESTS: dict = {}  # the digest of a module outside those, taken at its first use


def parts_digest(law_parts) -> str:
    """The package's digest, and that of every other module a law's functions come from.

    Functions that a law's functions call, rather than hold, are covered only if their
    module is one of the digested ones or holds one of the law's functions.
    """
    digests = []
    for value in law_parts._asdict().values():
        module = sys.modules.get(getattr(getattr(value, "py_func", value), "__module__", ""))
        path = getattr(module, "__file__", None)
        if path and Path(path).resolve() not in _DIGESTED:
            resolved = Path(path).resolve()
            if resolved not in _MODULE_DIGESTS:
                _MODULE_DIGESTS[resolved] = digest_files([resolved])
            digests.append(_MODULE_DIGESTS[resolved])
    return hashlib.sha256((PACKAGE_DIGEST + "".join(sorted(set(digests)))).encode()).hexdigest()


def compile_kernel(dispatcher, args, announce=None) -> tuple[float, bool]:
    """Load the kernel for the types of ``args`` from numba's cache, or compile it.

    ``announce(message)`` is called before a compilation, not before a load. Returns
    (seconds, whether it was compiled). The steps are those of numba's own
    ``Dispatcher.compile``, split so that a compilation can be announced.
    """
    start = time.perf_counter()
    signature = tuple(dispatcher.typeof_pyval(arg) for arg in args)
    with global_compiler_lock:
        if signature in dispatcher.overloads:
            return 0.0, False
        cached = dispatcher._cache.load_overload(signature, dispatcher.targetctx)
        if cached is not None:
            dispatcher.targetctx.insert_user_function(
                cached.entry_point, cached.fndesc, [cached.library]
            )
            dispatcher.add_overload(cached)
            return time.perf_counter() - start, False
        if announce is not None:
            announce("compiling the kernel for this configuration (first run only)")
        dispatcher.compile(signature)
    return time.perf_counter() - start, True


check_private_api()
