"""Running many small, independent jobs: in this process, in local processes, or on Dask.

Placement searches and sweeps both evaluate hundreds of small models. Their matrices
(~100-200 square) gain nothing from BLAS threads, and worker processes would fight over
the cores, so every path here runs BLAS single-threaded.
"""

from __future__ import annotations

import sys

import re
from concurrent.futures import as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Callable, Iterable, Iterator, Sequence

from ..scenario import ScenarioError
from ..study.parallel import (  # noqa: F401  (the local pool's primitives live with the study's pool)
    PARENT_WATCH_S, _die_with_parent, _end_pool, _worker_init, limit_blas_threads, local_pool)

__all__ = ["limit_blas_threads", "map_local", "run_all", "local_pool", "check_scheduler", "PoolError"]


def map_local(fn: Callable[[Any], Any], items: Sequence[Any], workers: int = 1, *,
              chunksize: int = 1) -> Iterator[Any]:
    """``fn(item)`` for every item, in order: here (``workers=1``) or in ``workers`` local processes.

    ``fn`` and the items must be picklable when ``workers > 1``.
    """
    if workers <= 1 or len(items) <= 1:
        with limit_blas_threads(1):
            for item in items:
                yield fn(item)
        return
    with local_pool(min(workers, len(items))) as pool:  # no idle processes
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
        with local_pool(min(workers, len(jobs))) as pool:
            futs = {pool.submit(fn, shared, arg): name for name, arg in jobs}
            for fut in as_completed(futs):
                try:
                    res = fut.result()
                except BrokenProcessPool as exc:
                    raise PoolError(f"workers: a worker process died while running {futs[fut]} (killed, out of "
                                    f"memory?); the finished jobs are kept: {exc}") from None
                yield futs[fut], res


class PoolError(ScenarioError):
    """A worker process or Dask worker died (not the job's own error: jobs record theirs)."""


_ADDRESS = re.compile(r"^(tcp|tls|ucx|ws|wss)://\[?[\w.\-:]+\]?:\d{1,5}$")


def check_scheduler(address: str | None) -> None:
    """``ScenarioError`` naming ``scheduler`` unless ``address`` looks like ``tcp://host:8786``.

    Only connect to a scheduler you trust: Dask's protocol deserialises pickles, so a
    scheduler (or anyone who can pose as one) can run code in this process.
    """
    if address is None:
        return
    if not isinstance(address, str) or not _ADDRESS.match(address.strip()):
        raise ScenarioError(f"scheduler: expected a Dask scheduler address PROTOCOL://HOST:PORT with PROTOCOL "
                            f"tcp, tls, ucx, ws or wss, e.g. tcp://127.0.0.1:8786 (got {address!r})")


def _run_dask(fn, shared, jobs, scheduler, client) -> Iterator[tuple[str, Any]]:
    try:
        from dask.distributed import Client, as_completed as dask_completed
    except ImportError:
        raise ScenarioError("scheduler: Dask is not installed; pip install 'flexdamp[dask]'") from None
    own = client is None
    if own:
        check_scheduler(scheduler)
        print(f"connecting to the Dask scheduler at {scheduler} (up to 10 s)", file=sys.stderr)  # a wait, said
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise ScenarioError(f"scheduler: cannot connect to {scheduler}: {exc}") from None
    try:
        data = client.scatter(shared, broadcast=True)
        futs = {client.submit(fn, data, arg, key=f"flexdamp-{name}", pure=False): name for name, arg in jobs}
        for fut in dask_completed(list(futs)):
            try:
                res = fut.result()
            except Exception as exc:  # fn never raises: a worker died, the scheduler cancelled or went away
                raise PoolError(f"scheduler: {futs[fut]} did not finish on Dask ({type(exc).__name__}: "
                                f"{' '.join(str(exc).split())[:200]}); the finished jobs are kept") from None
            yield futs[fut], res
    finally:
        if own:
            client.close()
