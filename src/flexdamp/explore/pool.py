"""Running many small, independent jobs: in this process, in local processes, or on Dask.

Placement searches and sweeps both evaluate hundreds of small models. Their matrices
(~100-200 square) gain nothing from BLAS threads, and worker processes would fight over
the cores, so every path here runs BLAS single-threaded.
"""

from __future__ import annotations

import contextlib
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, Callable, Iterable, Iterator, Sequence

from ..scenario import ScenarioError

__all__ = ["limit_blas_threads", "map_local", "run_all"]


def limit_blas_threads(n: int = 1):
    """Limit BLAS/LAPACK threads (a context manager; a no-op without ``threadpoolctl``).

    A 172-square Schur form is 3x slower with 2 threads than with 1 on a 2-core machine.
    """
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - optional
        return contextlib.nullcontext()
    return threadpool_limits(n)


_WORKER_LIMIT = None


def _worker_init() -> None:
    # kept in a global: the limit lasts as long as the worker process
    global _WORKER_LIMIT
    _WORKER_LIMIT = limit_blas_threads(1)


def map_local(fn: Callable[[Any], Any], items: Sequence[Any], workers: int = 1, *,
              chunksize: int = 1) -> Iterator[Any]:
    """``fn(item)`` for every item, in order: here (``workers=1``) or in ``workers`` local processes.

    ``fn`` and the items must be picklable when ``workers > 1``.
    """
    if workers <= 1:
        with limit_blas_threads(1):
            for item in items:
                yield fn(item)
        return
    with ProcessPoolExecutor(max_workers=workers, initializer=_worker_init) as pool:
        yield from pool.map(fn, items, chunksize=chunksize)


def run_all(fn: Callable[[Any, Any], Any], shared: Any, jobs: Iterable[tuple[str, Any]], *, workers: int = 1,
            scheduler: str | None = None, client: Any = None) -> Iterator[tuple[str, Any]]:
    """``(name, fn(shared, arg))`` for every job ``(name, arg)``, as each finishes.

    Parameters
    ----------
    fn : callable
        ``fn(shared, arg)``; must not raise (a worker's exception ends the run).
    shared : object
        The same for every job (sent to each Dask worker once).
    jobs : iterable of (str, object)
        A unique name (a Dask key) and the job's own argument.
    workers : int
        Local processes; 1 (or a single job) runs here.
    scheduler : str, optional
        A Dask distributed scheduler address (``tcp://host:8786``); needs ``dask[distributed]``.
    client : dask.distributed.Client, optional
        An existing Dask client (instead of ``scheduler``).
    """
    jobs = list(jobs)
    if scheduler is not None or client is not None:
        yield from _run_dask(fn, shared, jobs, scheduler, client)
    elif workers == 1 or len(jobs) <= 1:
        with limit_blas_threads(1):
            for name, arg in jobs:
                yield name, fn(shared, arg)
    else:
        with ProcessPoolExecutor(max_workers=workers, initializer=_worker_init) as pool:
            futs = {pool.submit(fn, shared, arg): name for name, arg in jobs}
            for fut in as_completed(futs):
                yield futs[fut], fut.result()


def _run_dask(fn, shared, jobs, scheduler, client) -> Iterator[tuple[str, Any]]:
    try:
        from dask.distributed import Client, as_completed as dask_completed
    except ImportError:
        raise ScenarioError("scheduler: Dask is not installed; pip install 'flexdamp[dask]'") from None
    own = client is None
    if own:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise ScenarioError(f"scheduler: cannot connect to {scheduler}: {exc}") from None
    try:
        data = client.scatter(shared, broadcast=True)
        futs = {client.submit(fn, data, arg, key=f"flexdamp-{name}", pure=False): name for name, arg in jobs}
        for fut in dask_completed(list(futs)):
            yield futs[fut], fut.result()
    finally:
        if own:
            client.close()
