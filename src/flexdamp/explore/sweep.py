"""Sweeps: run a grid or list of scenario variations, resumably, locally or on Dask.

A sweep spec (TOML)::

    base = "my_scenario.toml"        # optional, relative to the spec file
    name = "R_a sweep"               # optional

    [defaults]                       # optional: applies to every case
    actuator = "proof_mass"
    initial = "mode1"

    [grid]                           # Cartesian product
    "motor.R_a" = [1.0, 2.3, 5.0]
    controller = ["lqr", "energy_lqr"]

    [[cases]]                        # and/or an explicit list (crossed with the grid)
    actuator = "proof_mass"
    nodes = [2, 3, 4]
    [[cases]]
    actuator = "planar_truss"

Keys of a case: ``actuator``, ``nodes``, ``controller``, ``initial``, and any scenario
parameter by dotted path (``motor.R_a``, ``beam.n_elements``, ``proof_mass.secondary_mass``,
``simulation.t_max``...). Every case is validated before anything runs.

Each case runs :func:`flexdamp.study.run_case` (the same simulation, saturation and
indices as ``flexdamp simulate``). Its id is a hash of its parameters (stable across
runs and machines); its result goes to ``OUT/parts/<id>.json`` the moment it is done
(written to a temporary file and renamed, so a part is whole or absent). A resumed sweep
skips every id with a part; the tidy table (``results.csv``, and ``results.parquet``
when pyarrow is installed) is rebuilt from the parts. A case that fails is recorded
with its error (``error`` column) and the sweep goes on.

The parts: :mod:`~flexdamp.explore.sweep_spec` reads and validates a spec,
:mod:`~flexdamp.explore.sweep_run` runs one case and makes its row,
:mod:`~flexdamp.explore.sweep_store` keeps the folder, :mod:`~flexdamp.explore.pool` runs
the cases here, in local processes or on Dask; :func:`run_sweep` ties them together.
"""

from __future__ import annotations

import contextlib
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import pandas as pd

from ..scenario import ScenarioError
from .pool import run_all
from .sweep_run import case_row, run_one
from .sweep_spec import SPECIAL_KEYS, SweepCase, SweepSpec, case_id, load_spec
from .sweep_store import SweepStore

__all__ = ["SweepSpec", "SweepCase", "SweepResult", "load_spec", "run_sweep", "run_one", "case_id", "SPECIAL_KEYS"]


@dataclass
class SweepResult:
    """What :func:`run_sweep` did: the table of every finished case, and the ids it ran, skipped, saw fail."""

    table: pd.DataFrame
    ran: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: list[str] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)
    wall: float = 0.0
    parquet_note: str = ""
    notes: list[str] = field(default_factory=list)


def run_sweep(
    spec: SweepSpec,
    out: str | Path,
    *,
    workers: int = 1,
    scheduler: str | None = None,
    client: Any = None,
    resume: bool = True,
    retry_failed: bool = False,
    limit: int | None = None,
    progress: Callable[[str, int, int], None] | None = None,
) -> SweepResult:
    """Run the cases of ``spec`` not already in ``out`` (see the module docstring).

    Parameters
    ----------
    workers : int
        Local processes (``concurrent.futures``); 1 runs in this process.
    scheduler : str, optional
        A Dask distributed scheduler address (``tcp://host:8786``); needs ``dask[distributed]``.
    client : dask.distributed.Client, optional
        An existing Dask client (instead of ``scheduler``).
    resume : bool
        Keep finished cases in ``out`` (default); ``False`` clears the parts first.
    retry_failed : bool
        Rerun cases recorded with an error.
    limit : int, optional
        Stop after this many new cases (an interruption, for tests and trial runs).
    progress : callable, optional
        ``progress(description, done, total)`` after each case: its parameters
        (:meth:`SweepSpec.describe`), the cases finished so far (those of an earlier
        run included) and the spec's number of cases.
    """
    if not isinstance(workers, int) or workers < 1:
        raise ScenarioError(f"workers: must be an integer >= 1 (got {workers!r})")
    store = SweepStore(spec, out)
    done = store.open(resume)  # takes the folder's lock: released in the finally below
    wanted = {c.case_id for c in spec.cases}
    if retry_failed:
        done = {k: v for k, v in done.items() if not v.get("error")}
    skipped = [c.case_id for c in spec.cases if c.case_id in done]
    todo = [c for c in spec.cases if c.case_id not in done]
    if limit is not None:
        todo = todo[: max(0, limit)]
    by_job = {f"case-{c.case_id}": c for c in todo}
    result = SweepResult(table=pd.DataFrame(), skipped=skipped)
    t0 = time.perf_counter()
    try:
        # run_one is looked up here, at call time, so that a test can stand in for it
        jobs = run_all(run_one, spec.raw, [(name, c.params) for name, c in by_job.items()], workers=workers,
                       scheduler=scheduler, client=client)
        with contextlib.closing(jobs):
            for name, res in jobs:
                case = by_job[name]
                row = case_row(case, res)
                store.save(row)
                done[case.case_id] = row
                result.ran.append(case.case_id)
                if row.get("error"):
                    result.failed.append(case.case_id)
                if store.tables_due():  # incremental: the tables follow the parts
                    store.write_tables({k: v for k, v in done.items() if k in wanted})
                if progress is not None:
                    progress(spec.describe(case), len(skipped) + len(result.ran), len(spec.cases))
    finally:
        # whatever happened (Ctrl-C included), the table holds every finished case
        try:
            finished = {k: v for k, v in done.items() if k in wanted}
            result.files, result.parquet_note = store.write_tables(finished)
            result.table = store.table(finished)
            result.wall = time.perf_counter() - t0
            result.notes = list(store.notes)
        finally:
            store.close()
    return result
