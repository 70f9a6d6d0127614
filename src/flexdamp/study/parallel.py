"""Run independent jobs of a study in a few local processes (fork), results in order.

The study's runs are independent and small (tens of states): worth a process each on a
multi-core machine, not worth shipping plants and designs through pickles. On a platform
with ``fork`` the jobs are closures inherited by the workers, and only an index goes in and
the job's (picklable) return value comes back; elsewhere, or with ``jobs = 1``, they run
here one after the other.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any, Callable, Sequence

__all__ = ["run_jobs", "default_jobs"]

_JOBS: Sequence[Callable[[], Any]] = ()


def default_jobs() -> int:
    """Two processes where there are two cores or more (the study measured: more do not pay)."""
    return max(1, min(2, os.cpu_count() or 1))


def _call(i: int) -> Any:
    return _JOBS[i]()


def run_jobs(jobs: Sequence[Callable[[], Any]], workers: int = 1,
             done: Callable[[int, Any], None] | None = None,
             costs: Sequence[float] | None = None) -> list[Any]:
    """``[job() for job in jobs]``, on up to ``workers`` processes; ``done(i, result)`` as each finishes.

    ``costs`` (any scale) are the jobs' expected run times: the costliest start first, so that
    no long job starts last while the other processes sit idle (longest-processing-time
    order); the results stay in the order of ``jobs``. An exception in a job is raised here
    (the first one, after the pool is shut down).
    """
    global _JOBS
    workers = max(1, min(workers, len(jobs)))
    if workers == 1 or "fork" not in mp.get_all_start_methods():
        out = []
        for i, job in enumerate(jobs):
            out.append(job())
            if done:
                done(i, out[-1])
        return out
    order = range(len(jobs)) if costs is None else sorted(range(len(jobs)), key=lambda i: -costs[i])
    _JOBS = jobs
    results: list[Any] = [None] * len(jobs)
    try:
        with ProcessPoolExecutor(workers, mp_context=mp.get_context("fork")) as pool:
            futures = {pool.submit(_call, i): i for i in order}
            for fut in as_completed(futures):
                i = futures[fut]
                results[i] = fut.result()
                if done:
                    done(i, results[i])
    finally:
        _JOBS = ()
    return results
