"""Run independent jobs of a study in a few local processes (fork), results in order.

The study's runs are independent and small (tens of states): worth a process each on a
multi-core machine, not worth shipping plants and designs through pickles. On a platform
with ``fork`` the jobs are closures inherited by the workers, and only an index goes in and
the job's (picklable) return value comes back; elsewhere, or with ``jobs = 1``, they run
here one after the other.

Jobs of several kinds (the study's cases, the sensitivity's runs) can share one pool
(:func:`run_groups`): the next group's jobs fill the processes the last long jobs of a
group leave idle, and a failure in one group does not lose another's results.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from typing import Any, Callable, Sequence

__all__ = ["JobGroup", "Ticker", "run_jobs", "run_groups", "default_jobs"]

_JOBS: Sequence[Callable[[], Any]] = ()


def default_jobs() -> int:
    """Two processes where there are two cores or more (the study measured: more do not pay)."""
    return max(1, min(2, os.cpu_count() or 1))


def _call(i: int) -> Any:
    return _JOBS[i]()


@dataclass
class Ticker:
    """The work finished so far, told to a ``progress(description, done, total)`` callback.

    One counter for every job group's ``done`` and every search's progress: ``tick(what, n)``
    adds ``n`` (runs, placements) and calls ``progress`` (when there is one) with the sum.
    """

    progress: Callable[[str, int, int | None], None] | None
    total: int | None
    done: int = 0

    def __call__(self, description: str, n: int = 1) -> None:
        self.done += n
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
            with ProcessPoolExecutor(workers, mp_context=mp.get_context("fork")) as pool:
                futures = {pool.submit(_call, offsets[k] + i): (k, i)
                           for k, g in enumerate(groups) for i in g.order()}
                try:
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
                except BaseException:
                    pool.shutdown(wait=False, cancel_futures=True)
                    raise
    except KeyboardInterrupt as stop:
        for k in range(len(groups)):
            if left[k] > 0 and failed[k] is None:
                failed[k] = stop
    finally:
        _JOBS = ()
    return [f if f is not None else r for f, r in zip(failed, results)]
