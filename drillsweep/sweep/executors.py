"""Where a sweep's tiles run: loky's process pools or Dask, behind one small interface.

``run_unordered(calls, ...)`` takes the tiles' calls and yields each result as soon as
its tile finishes, so that the scheduler saves it at once. A worker that dies costs its
own tile only:

- ``loky``: each worker is a one-process pool of its own (loky's ``ProcessPoolExecutor``),
  so that the death of one breaks no other; the tile it was running is handed out again
  to a fresh worker, up to ``max_attempts`` times (and the one queued behind it, which
  never started, with it). Each worker holds ``IN_FLIGHT`` tiles, so that it never waits
  while the scheduler saves a tile. The workers stay up between sweeps of one
  process (the label check's reruns reuse them, kernels loaded) until
  ``shutdown_workers()`` or exit.
- ``dask``: the tiles go through joblib's Dask backend to the client's cluster; its
  scheduler reruns the tile of a worker that died on another worker
  (``distributed.scheduler.allowed-failures`` times), the other workers' tiles carry on.
  ``dask_client`` connects to the scheduler at ``parallel.address``, or starts a
  local cluster.

``terminate_as_interrupt()`` makes SIGTERM end the workers as Ctrl-C does.
"""

import atexit
import contextlib
import signal
import threading
import warnings
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, wait

from joblib.externals.loky import ProcessPoolExecutor
from joblib.externals.loky.process_executor import BrokenProcessPool

from ..validation import ParameterError


class WorkersDied(RuntimeError):
    """The workers of one tile died ``max_attempts`` times."""


_WORKERS: list = []  # the loky workers of this process, one-process pools


def _worker(slot: int) -> ProcessPoolExecutor:
    while len(_WORKERS) <= slot:
        _WORKERS.append(None)
    executor = _WORKERS[slot]
    if executor is not None and executor._flags.broken is not None:  # died while idle
        _retire(slot)
    if _WORKERS[slot] is None:
        _WORKERS[slot] = ProcessPoolExecutor(max_workers=1)
    return _WORKERS[slot]


def _retire(slot: int) -> None:
    executor, _WORKERS[slot] = _WORKERS[slot], None
    if executor is not None:
        executor.shutdown(wait=False, kill_workers=True)


def shutdown_workers() -> None:
    """Stop this process's loky workers (they start again when needed)."""
    for slot in range(len(_WORKERS)):
        _retire(slot)


atexit.register(shutdown_workers)


def run_unordered(
    calls: Sequence[tuple[Callable, tuple]],
    *,
    backend: str = "loky",
    n_jobs: int = 2,
    client=None,
    max_attempts: int = 3,
) -> Iterator[tuple[int, object]]:
    """Yield ``(k, calls[k][0](*calls[k][1]))`` for every call, in the order they finish.

    ``client`` is the Dask client for ``backend = "dask"``. Raises ``WorkersDied`` when
    one call's workers died ``max_attempts`` times.
    """
    if backend == "dask":
        yield from _dask(calls, client)
    else:
        yield from _loky(calls, n_jobs, max_attempts)


IN_FLIGHT = 2  # tiles handed to each loky worker at once: the next is queued while one runs


def _loky(calls, n_jobs: int, max_attempts: int):
    pending = list(range(len(calls)))[::-1]  # popped from the end: in order
    deaths = [0] * len(calls)
    running = {}  # future -> (worker slot, call, its executor)
    queue = {}  # executor -> its futures in the order they were handed to it
    finished = False

    def start(slot: int) -> None:
        if pending:
            k = pending.pop()
            function, arguments = calls[k]
            try:
                executor = _worker(slot)
                future = executor.submit(function, *arguments)
            except BrokenProcessPool:  # the worker died between its check and now
                _retire(slot)
                executor = _worker(slot)
                future = executor.submit(function, *arguments)
            running[future] = (slot, k, executor)
            queue.setdefault(executor, []).append(future)

    try:
        for slot in range(min(n_jobs, len(calls))):
            for _ in range(IN_FLIGHT):
                start(slot)
        while running:
            done, _ = wait(running, return_when=FIRST_COMPLETED)
            # the finished tiles first: a tile whose workers died for good is raised
            # only after the others that came back with it are handed on
            for future in sorted(done, key=lambda f: f.exception() is not None):
                slot, k, executor = running.pop(future)
                was_running = queue[executor][0] is future  # not merely queued behind
                queue[executor].remove(future)
                try:
                    result = future.result()
                except BrokenProcessPool as error:  # this worker died, no other
                    if _WORKERS[slot] is executor:
                        _retire(slot)
                    if was_running:
                        deaths[k] += 1
                        if deaths[k] >= max_attempts:
                            raise WorkersDied(
                                f"the workers of one tile died {deaths[k]} times ({error})"
                            ) from error
                        warnings.warn(
                            f"a worker died ({type(error).__name__}); its tile runs again",
                            stacklevel=4,
                        )
                    pending.append(k)
                else:
                    yield k, result
                while sum(1 for s, _, _ in running.values() if s == slot) < IN_FLIGHT and pending:
                    start(slot)
        finished = True
    finally:
        if not finished:  # interrupted, or an error: no worker outlives the sweep's end
            shutdown_workers()


def _dask(calls, client):
    """Through joblib's Dask backend, as the tiles finish."""
    from distributed.scheduler import KilledWorker
    from joblib import Parallel, delayed, parallel_config

    with parallel_config(backend="dask"):
        jobs = Parallel(return_as="generator_unordered")
        try:
            yield from jobs(delayed(_keyed)(k, *call) for k, call in enumerate(calls))
        except KilledWorker as error:
            message = f"the workers of one tile died again and again ({error})"
            raise WorkersDied(message) from error


def _keyed(k: int, function: Callable, arguments: tuple):
    return k, function(*arguments)


DASK_CONNECT_SECONDS = 10  # how long to wait for a Dask scheduler before refusing it


def connect(address: str):
    """A Dask client of the scheduler at ``address``, or a ParameterError naming it."""
    from dask.distributed import Client

    try:
        return Client(address, timeout=f"{DASK_CONNECT_SECONDS}s")
    except Exception as error:  # noqa: BLE001 - whatever answers there, it is no scheduler
        raise ParameterError(
            "parallel.address",
            address,
            f"the address of a running Dask scheduler (none answered within "
            f"{DASK_CONNECT_SECONDS} s: {type(error).__name__})",
        ) from None


@contextlib.contextmanager
def dask_client(backend: str, address: str | None, n_jobs: int):
    """The Dask client of a ``dask`` sweep: of the scheduler at ``address``, or of a
    local cluster of ``n_jobs`` worker processes; None for another ``backend``."""
    if backend != "dask":
        yield None
        return
    import logging

    from dask.distributed import Client, LocalCluster

    # distributed's INFO lines (workers starting and stopping) bury the summary
    logging.getLogger("distributed").setLevel(logging.WARNING)
    if address:
        client = connect(address)
    else:
        cluster = LocalCluster(
            n_workers=n_jobs, threads_per_worker=1, processes=True, dashboard_address=None
        )
        client = Client(cluster)
    try:
        yield client
    finally:
        client.close()
        if not address:
            cluster.close()


@contextlib.contextmanager
def terminate_as_interrupt():
    """Turn SIGTERM into KeyboardInterrupt, so that every cleanup runs as on Ctrl-C.

    A process killed by SIGTERM's default action runs no exit hooks: loky's workers
    would outlive it (idle, holding its stdout and stderr) and a map being written
    would leave its temporary file. The command line holds this for its whole run,
    ``execute`` for the part that has workers.
    """

    def handler(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
