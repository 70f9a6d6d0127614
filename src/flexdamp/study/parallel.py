"""Run independent jobs of a study in a few local processes (fork), results in order.

The study's runs are independent and small (tens of states): worth a process each on a
multi-core machine, not worth shipping plants and designs through pickles. On a platform
with ``fork`` the jobs are closures inherited by the workers, and only an index goes in and
the job's (picklable) return value comes back; elsewhere, or with ``jobs = 1``, they run
here one after the other.

Jobs of several kinds (the study's cases, the sensitivity's runs) can share one pool
(:func:`run_groups`): the next group's jobs fill the processes the last long jobs of a
group leave idle, and a failure in one group does not lose another's results.

Every local pool of flexdamp is :func:`local_pool` (here; ``explore.pool`` uses it too): its
workers run BLAS single-threaded, ignore Ctrl-C, take SIGTERM plainly and die with the process
that started them, and a stopped command ends them at once.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any, Callable, Iterator, Sequence

__all__ = ["JobGroup", "Ticker", "run_jobs", "run_groups", "default_jobs", "limit_blas_threads", "local_pool"]

_JOBS: Sequence[Callable[[], Any]] = ()


def default_jobs() -> int:
    """Two processes where there are two cores or more (the study measured: more do not pay)."""
    return max(1, min(2, os.cpu_count() or 1))


def limit_blas_threads(n: int = 1):
    """Limit BLAS/LAPACK threads (a context manager; a no-op without ``threadpoolctl``).

    A 172-square Schur form is 3x slower with 2 threads than with 1 on a 2-core machine.
    """
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - optional
        return contextlib.nullcontext()
    import scipy.linalg  # noqa: F401  (SciPy ships its own OpenBLAS: loaded, so that the limit reaches it)
    return threadpool_limits(n)


_WORKER_LIMIT = None
_PR_SET_PDEATHSIG = 1
#: How often (s) a worker's watch thread checks that its parent is still there.
PARENT_WATCH_S = 0.5


def _die_with_parent(parent: int) -> None:
    """End this worker when the process that started it ends, however it ends (SIGKILL and OOM too).

    Linux: ``prctl(PR_SET_PDEATHSIG, SIGKILL)`` makes the kernel kill us the moment our
    parent dies. Everywhere (and in case the parent died before the prctl): a daemon thread
    that exits the process as soon as our parent process id changes (re-parented to init or
    a subreaper). Without this, a killed ``flexdamp sweep -j N`` left its workers running
    for good, holding its pipes open.
    """
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):  # pragma: no cover - no libc prctl: the thread below suffices
            pass
    # our parent is the main process (fork, spawn) or a fork server that lives as long as it
    start = os.getppid()
    if start == 1 or not _alive(parent):
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(PARENT_WATCH_S)
            if os.getppid() != start or not _alive(parent):
                os._exit(1)

    threading.Thread(target=watch, name="flexdamp-parent-watch", daemon=True).start()


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # exists, owned by someone else
        return True
    return True


def _worker_init(parent: int | None = None) -> None:
    # a worker ignores Ctrl-C (the main process handles it and ends the pool), takes SIGTERM plainly
    # (not the handler a forked worker inherits from the CLI) and dies with its parent
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if parent is not None:
        _die_with_parent(parent)
    # kept in a global: the limit lasts as long as the worker process
    global _WORKER_LIMIT
    _WORKER_LIMIT = limit_blas_threads(1)


@contextlib.contextmanager
def local_pool(workers: int, context: Any = None) -> Iterator[ProcessPoolExecutor]:
    """A process pool whose workers die with this process, and are ended at once when the caller stops.

    The one cleanup path of every local pool: on any exit other than a normal one (an
    exception, Ctrl-C, SIGTERM turned into an exception by the CLI, a generator closed
    early) the queued jobs are cancelled and the workers terminated, not waited for.
    """
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=context, initializer=_worker_init,
                               initargs=(os.getpid(),))
    try:
        yield pool
    except BaseException:
        _end_pool(pool)
        raise
    else:
        pool.shutdown(wait=True)


def _end_pool(pool: ProcessPoolExecutor) -> None:
    procs = list((getattr(pool, "_processes", None) or {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    # SIGKILL: a worker holds nothing to save (the parts are written here), and a worker still
    # starting up could otherwise run the handlers it inherited and print a traceback
    for proc in procs:
        with contextlib.suppress(Exception):
            proc.kill()
    for proc in procs:
        with contextlib.suppress(Exception):
            proc.join(timeout=5)


def _call(i: int) -> Any:
    return _JOBS[i]()


@dataclass
class Ticker:
    """The work finished so far, told to a ``progress(description, done, total)`` callback.

    One counter for every job group's ``done`` and every search's progress: ``tick(what, n)``
    adds ``n`` (runs, placements) and calls ``progress`` (when there is one) with the sum. Made,
    it tells ``progress`` its total at 0 done: a display shows the work from its start, not from
    the end of its first item.
    """

    progress: Callable[[str, int, int | None], None] | None
    total: int | None
    done: int = 0

    def __post_init__(self) -> None:
        if self.progress is not None:
            self.progress("starting", self.done, self.total)

    def __call__(self, description: str, n: int = 1) -> None:
        self.done += n
        if self.progress is not None:
            self.progress(description, self.done, self.total)

    def expect(self, more: int, description: str = "") -> None:
        """The total once it is known: ``more`` items after those done so far."""
        self.total = self.done + more
        if self.progress is not None:
            self.progress(description, self.done, self.total)


@dataclass
class JobGroup:
    """Independent jobs of one kind for :func:`run_groups`.

    Attributes
    ----------
    jobs : sequence of callables
        Each returns a picklable value.
    done : callable, optional
        ``done(i, result)`` as job ``i`` finishes (progress display).
    costs : sequence of float, optional
        The jobs' expected run times (any scale): the costliest start first, so that no long
        job starts last while the other processes sit idle (longest-processing-time order).
    """

    jobs: Sequence[Callable[[], Any]]
    done: Callable[[int, Any], None] | None = None
    costs: Sequence[float] | None = None

    def order(self) -> list[int]:
        n = len(self.jobs)
        return list(range(n)) if self.costs is None else sorted(range(n), key=lambda i: -self.costs[i])

    def run(self, workers: int = 1) -> list[Any]:
        """The jobs' results in their order, on up to ``workers`` processes; the first exception
        one of them raised is raised here."""
        out = run_groups([self], workers)[0]
        if isinstance(out, BaseException):
            raise out
        return out


def run_jobs(jobs: Sequence[Callable[[], Any]], workers: int = 1,
             done: Callable[[int, Any], None] | None = None,
             costs: Sequence[float] | None = None) -> list[Any]:
    """``[job() for job in jobs]``, on up to ``workers`` processes; ``done(i, result)`` as each finishes.

    ``costs``: see :class:`JobGroup`; the results stay in the order of ``jobs``. An exception
    in a job is raised here (the first one, after the pool is shut down).
    """
    return JobGroup(jobs, done, costs).run(workers)


def run_groups(groups: Sequence[JobGroup], workers: int = 1) -> list[list[Any] | BaseException]:
    """Every group's jobs on one pool of up to ``workers`` processes: per group, its results in
    the order of its jobs, or the first exception one of its jobs raised.

    A group's jobs start before the next group's (each group longest first): the first
    group finishes first, and the next one's jobs fill the processes its last jobs leave
    idle. An interrupt (Ctrl-C) stops the pool: the groups whose every job had finished keep
    their results, the others get the ``KeyboardInterrupt``.
    """
    global _JOBS
    offsets, flat = [], []
    for g in groups:
        offsets.append(len(flat))
        flat += list(g.jobs)
    results: list[list[Any]] = [[None] * len(g.jobs) for g in groups]
    failed: list[BaseException | None] = [None] * len(groups)
    left = [len(g.jobs) for g in groups]

    def finished(k: int, i: int, got: Any = None, exc: BaseException | None = None) -> None:
        left[k] -= 1
        if exc is not None:
            failed[k] = failed[k] or exc
            return
        results[k][i] = got
        if groups[k].done:
            groups[k].done(i, got)

    workers = max(1, min(workers, len(flat)))
    try:
        if workers == 1 or "fork" not in mp.get_all_start_methods():
            for k, g in enumerate(groups):
                for i, job in enumerate(g.jobs):
                    try:
                        got = job()
                    except Exception as exc:  # the group's other jobs need not run
                        finished(k, i, exc=exc)
                        break
                    finished(k, i, got)
        else:
            _JOBS = flat
            # the one local pool (its workers die with this process and are ended at once on a stop), forked
            with local_pool(workers, mp.get_context("fork")) as pool:
                futures = {pool.submit(_call, offsets[k] + i): (k, i)
                           for k, g in enumerate(groups) for i in g.order()}
                for fut in as_completed(futures):
                    k, i = futures[fut]
                    if fut.cancelled():
                        continue
                    exc = fut.exception()
                    finished(k, i, None if exc else fut.result(), exc)
                    if exc is not None:  # the group's other jobs need not run
                        for f, (kk, _) in futures.items():
                            if kk == k:
                                f.cancel()
    except KeyboardInterrupt as stop:
        for k in range(len(groups)):
            if left[k] > 0 and failed[k] is None:
                failed[k] = stop
    finally:
        _JOBS = ()
    return [f if f is not None else r for f, r in zip(failed, results)]
