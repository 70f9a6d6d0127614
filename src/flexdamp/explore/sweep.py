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
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import pandas as pd

from ..control import check_controller
from ..scenario.params import ScenarioError, deep_merge
from ..scenario import read_toml, scenario_from_dict

__all__ = ["SweepSpec", "SweepCase", "SweepResult", "load_spec", "run_sweep", "run_one", "SPECIAL_KEYS"]

SPECIAL_KEYS = ("actuator", "nodes", "controller", "initial")
_SPEC_KEYS = ("base", "name", "description", "defaults", "grid", "cases")


@dataclass(frozen=True)
class SweepCase:
    """One variation: its stable id and its parameters (special keys and dotted scenario paths)."""

    case_id: str
    params: dict[str, Any]
    where: str

    def overrides(self, raw: dict | None = None) -> dict:
        """The dotted scenario parameters as a nested override dict.

        ``study.cases`` is narrowed to this case's actuator (its ``nodes``, else the base
        scenario's case of that type), so the other types' study placements need not fit
        a beam the case changes.
        """
        out: dict = {}
        kind, nodes = self.params.get("actuator"), self.params.get("nodes")
        if kind is not None:
            base_cases = (raw or {}).get("study", {}).get("cases", [])
            mine = [{"actuator": kind, "nodes": nodes}] if nodes else [c for c in base_cases if c.get("actuator") == kind]
            out["study"] = {"cases": mine}
        for key, value in self.params.items():
            if key in SPECIAL_KEYS:
                continue
            *head, last = key.split(".")
            d = out
            for h in head:
                d = d.setdefault(h, {})
            d[last] = value
        return out


@dataclass
class SweepSpec:
    """A validated sweep: the merged base scenario (as a dict) and the cases."""

    raw: dict
    cases: list[SweepCase]
    varied: list[str]
    name: str = "sweep"
    base_hash: str = ""


@dataclass
class SweepResult:
    table: pd.DataFrame
    ran: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: list[str] = field(default_factory=list)
    files: list[Path] = field(default_factory=list)
    wall: float = 0.0
    parquet_note: str = ""


def case_id(params: dict[str, Any]) -> str:
    """12 hex digits of the SHA-1 of the case's parameters (sorted keys, JSON)."""
    text = json.dumps(params, sort_keys=True, default=str)
    return hashlib.sha1(text.encode()).hexdigest()[:12]


def _check_key(key: str, raw: dict, where: str) -> None:
    if key in SPECIAL_KEYS:
        return
    parts = key.split(".")
    if len(parts) < 2 or not all(parts):
        raise ScenarioError(f"{where}.{key}: expected one of {', '.join(SPECIAL_KEYS)} or a dotted scenario "
                            "parameter such as motor.R_a")
    d: Any = raw
    for i, p in enumerate(parts):
        if not isinstance(d, dict) or p not in d:
            known = ", ".join(sorted(d)) if isinstance(d, dict) else ""
            raise ScenarioError(f"{where}.{key}: no scenario parameter {'.'.join(parts[: i + 1])!r}"
                                + (f"; known here: {known}" if known else ""))
        d = d[p]


def load_spec(path: str | Path | None = None, *, text: str | None = None, spec: dict | None = None) -> SweepSpec:
    """Read and validate a sweep spec (a file, TOML text or a dict); nothing runs.

    Raises ``ScenarioError`` naming the field (``grid.motor.R_a: ...``, ``cases[2]: ...``).
    """
    import tomllib

    base_dir = Path(".")
    if spec is None:
        if text is None:
            p = Path(path)
            try:
                text = p.read_text(encoding="utf-8")
            except FileNotFoundError:
                raise ScenarioError(f"spec {p}: no such file") from None
            base_dir = p.parent
        try:
            spec = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ScenarioError(f"spec: invalid TOML: {exc}") from None
    unknown = [k for k in spec if k not in _SPEC_KEYS]
    if unknown:
        raise ScenarioError(f"{unknown[0]}: unknown sweep key; allowed: {', '.join(_SPEC_KEYS)}")
    raw = read_toml(None)
    base_text = ""
    if spec.get("base"):
        if not isinstance(spec["base"], str):
            raise ScenarioError(f"base: must be a path to a scenario TOML (got {spec['base']!r})")
        bp = Path(spec["base"])
        bp = bp if bp.is_absolute() else base_dir / bp
        user = read_toml(bp)
        raw = deep_merge(raw, user)
        base_text = json.dumps(user, sort_keys=True, default=str)
    defaults = spec.get("defaults", {})
    grid = spec.get("grid", {})
    listed = spec.get("cases", [])
    for name, val, kind in (("defaults", defaults, dict), ("grid", grid, dict), ("cases", listed, list)):
        if not isinstance(val, kind):
            raise ScenarioError(f"{name}: must be a {'table' if kind is dict else 'list of tables'}")
    for key in defaults:
        _check_key(key, raw, "defaults")
    for key, values in grid.items():
        _check_key(key, raw, "grid")
        if not isinstance(values, list) or not values:
            raise ScenarioError(f"grid.{key}: must be a non-empty list of values (got {values!r})")
    for i, c in enumerate(listed):
        if not isinstance(c, dict):
            raise ScenarioError(f"cases[{i}]: must be a table")
        for key in c:
            _check_key(key, raw, f"cases[{i}]")
    if not grid and not listed:
        raise ScenarioError("grid: the spec has neither a grid nor cases; nothing to sweep")
    keys = list(grid)
    combos = [dict(zip(keys, vals)) for vals in itertools.product(*(grid[k] for k in keys))] if keys else [{}]
    bases = listed or [{}]
    cases: list[SweepCase] = []
    seen: dict[str, str] = {}
    varied: list[str] = []
    for i, c in enumerate(bases):
        for j, g in enumerate(combos):
            params = {**defaults, **c, **g}
            params.setdefault("initial", "mode1")
            where = (f"cases[{i}]" if listed else "grid") + (f" x grid[{j}]" if keys and listed else
                                                                (f"[{j}]" if keys else ""))
            if "actuator" not in params:
                raise ScenarioError(f"{where}: no actuator (give actuator in [defaults], the grid or the case)")
            cid = case_id(params)
            if cid in seen:
                raise ScenarioError(f"{where}: duplicate of {seen[cid]} (same parameters)")
            seen[cid] = where
            cases.append(SweepCase(cid, params, where))
            for k in params:
                if k not in varied:
                    varied.append(k)
    for case in cases:
        _validate_case(raw, case)
    digest = hashlib.sha1(base_text.encode()).hexdigest()[:12]
    return SweepSpec(raw=raw, cases=cases, varied=varied, name=str(spec.get("name", "sweep")), base_hash=digest)


def _validate_case(raw: dict, case: SweepCase) -> None:
    p = case.params
    try:
        sc = scenario_from_dict(raw, case.overrides(raw))
        if p.get("controller") is not None:
            check_controller(p["controller"])
        nodes = p.get("nodes")
        if nodes is not None and (not isinstance(nodes, list) or not all(isinstance(n, int) for n in nodes)):
            raise ScenarioError(f"nodes: must be a list of integers (got {nodes!r})")
        sc.actuators(p["actuator"], nodes or None, where="nodes")
        sc.initial_energy(str(p["initial"]))
    except ValueError as exc:
        raise ScenarioError(f"{case.where}: {exc}") from None


def _clean(v: Any) -> Any:
    if hasattr(v, "item"):
        v = v.item()
    return v


def run_one(raw: dict, params: dict[str, Any]) -> dict[str, Any]:
    """Run one case (in any process or on any Dask worker): a flat result row, never raises.

    ``error`` is empty on success, else ``Type: message``.
    """
    from ..study.cases import ROW_COLUMNS, run_case

    case = SweepCase("", params, "")
    t0 = time.perf_counter()
    out: dict[str, Any] = {}
    try:
        from .placement import limit_blas_threads

        with limit_blas_threads(1):
            sc = scenario_from_dict(raw, case.overrides(raw))
            res = run_case(sc, params["actuator"], params.get("nodes") or None, str(params["initial"]),
                           controller=params.get("controller"))
        out = {k: _clean(v) for k, v in res.row.items()}
        out["error"] = ""
    except Exception as exc:  # recorded, the sweep goes on
        out = {k: None for k in ROW_COLUMNS}
        out["error"] = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
        out["traceback"] = traceback.format_exc(limit=4)
    out["case_seconds"] = time.perf_counter() - t0
    out["host"] = os.uname().nodename
    return out


def _row(case: SweepCase, result: dict[str, Any]) -> dict[str, Any]:
    row: dict[str, Any] = {"case_id": case.case_id}
    for k, v in case.params.items():
        row[k] = ",".join(map(str, v)) if isinstance(v, list) else v
    for k, v in result.items():
        if k in SPECIAL_KEYS and row.get(k) is not None and v in (None, ""):
            continue
        if k in SPECIAL_KEYS and k in row:
            continue  # the case's own value (nodes "" means the class's place)
        row[k] = v
    return row


def _write_part(parts: Path, row: dict[str, Any]) -> None:
    tmp = parts / f".{row['case_id']}.json.tmp"
    tmp.write_text(json.dumps(row, default=str))
    os.replace(tmp, parts / f"{row['case_id']}.json")


def _read_parts(parts: Path) -> dict[str, dict]:
    out = {}
    for f in sorted(parts.glob("*.json")):
        try:
            row = json.loads(f.read_text())
        except (OSError, json.JSONDecodeError):
            continue  # a damaged part (cannot happen with rename, but never trust it): rerun
        out[row["case_id"]] = row
    return out


def _table(spec: SweepSpec, done: dict[str, dict]) -> pd.DataFrame:
    rows = [done[c.case_id] for c in spec.cases if c.case_id in done]
    df = pd.DataFrame(rows)
    if "traceback" in df:
        df = df.drop(columns="traceback")
    if not df.empty:
        front = ["case_id"] + [k for k in spec.varied if k in df]
        df = df[front + [c for c in df.columns if c not in front]]
    return df


def write_tables(spec: SweepSpec, out: Path, done: dict[str, dict]) -> tuple[list[Path], str]:
    df = _table(spec, done)
    files = [out / "results.csv"]
    df.to_csv(files[0], index=False)
    note = ""
    try:
        import pyarrow  # noqa: F401

        pq = out / "results.parquet"
        df.astype({c: "string" for c in df.columns if df[c].dtype == object}).to_parquet(pq, index=False)
        files.append(pq)
    except ImportError:
        note = "pyarrow is not installed: results.parquet not written (pip install 'flexdamp[parquet]')"
    return files, note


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
    progress: bool | Callable[[str, int, int], None] = False,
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
    progress : bool or callable
        A rich progress bar on stderr, or ``callback(description, done, total)``.
    """
    if not isinstance(workers, int) or workers < 1:
        raise ScenarioError(f"workers: must be an integer >= 1 (got {workers!r})")
    out = Path(out)
    parts = out / "parts"
    parts.mkdir(parents=True, exist_ok=True)
    manifest = out / "sweep.json"
    if manifest.exists() and resume:
        old = json.loads(manifest.read_text())
        if old.get("base_hash") != spec.base_hash:
            raise ScenarioError(f"resume: the base scenario changed since the sweep in {out} started; "
                                "use --no-resume or another --out")
    if not resume:
        for f in parts.glob("*.json"):
            f.unlink()
    manifest.write_text(json.dumps({"name": spec.name, "base_hash": spec.base_hash, "n_cases": len(spec.cases),
                                    "case_ids": [c.case_id for c in spec.cases]}, indent=1))
    done = _read_parts(parts)
    wanted = {c.case_id for c in spec.cases}
    if retry_failed:
        done = {k: v for k, v in done.items() if not v.get("error")}
    skipped = [c.case_id for c in spec.cases if c.case_id in done]
    todo = [c for c in spec.cases if c.case_id not in done]
    if limit is not None:
        todo = todo[: max(0, limit)]
    result = SweepResult(table=pd.DataFrame(), skipped=skipped)
    t0 = time.perf_counter()

    def finish(case: SweepCase, res: dict) -> None:
        row = _row(case, res)
        _write_part(parts, row)
        done[case.case_id] = row
        result.ran.append(case.case_id)
        if row.get("error"):
            result.failed.append(case.case_id)

    with _Progress(progress, len(spec.cases), len(skipped)) as bar:
        try:
            if scheduler is not None or client is not None:
                _run_dask(spec, todo, scheduler, client, finish, bar)
            elif workers == 1 or len(todo) <= 1:
                for case in todo:
                    finish(case, run_one(spec.raw, case.params))
                    bar.advance(case)
            else:
                from concurrent.futures import ProcessPoolExecutor, as_completed

                with ProcessPoolExecutor(max_workers=workers) as pool:
                    futs = {pool.submit(run_one, spec.raw, c.params): c for c in todo}
                    for fut in as_completed(futs):
                        finish(futs[fut], fut.result())
                        bar.advance(futs[fut])
        finally:
            # whatever happened (Ctrl-C included), the table holds every finished case
            result.files, result.parquet_note = write_tables(spec, out, {k: v for k, v in done.items() if k in wanted})
            result.table = _table(spec, {k: v for k, v in done.items() if k in wanted})
            result.wall = time.perf_counter() - t0
    return result


def _run_dask(spec, todo, scheduler, client, finish, bar) -> None:
    try:
        from dask.distributed import Client, as_completed
    except ImportError:
        raise ScenarioError("scheduler: Dask is not installed; pip install 'flexdamp[dask]'") from None
    own = client is None
    if own:
        try:
            client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            raise ScenarioError(f"scheduler: cannot connect to {scheduler}: {exc}") from None
    try:
        raw = client.scatter(spec.raw, broadcast=True)
        futs = {}
        for c in todo:
            futs[client.submit(run_one, raw, c.params, key=f"flexdamp-case-{c.case_id}", pure=False)] = c
        for fut in as_completed(list(futs)):
            finish(futs[fut], fut.result())
            bar.advance(futs[fut])
    finally:
        if own:
            client.close()


class _Progress:
    def __init__(self, progress, total: int, already: int):
        self.progress, self.total, self.count = progress, total, already
        self._bar = None

    def __enter__(self):
        if self.progress is True:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn, \
                TimeRemainingColumn

            self._bar = Progress(TextColumn("[bold]{task.description}"), BarColumn(), MofNCompleteColumn(),
                                 TimeElapsedColumn(), TimeRemainingColumn(), console=Console(stderr=True))
            self._bar.__enter__()
            self._task = self._bar.add_task("sweep", total=self.total, completed=self.count)
        return self

    def advance(self, case: SweepCase) -> None:
        self.count += 1
        desc = f"done {case.case_id} ({case.params.get('actuator')})"
        if self._bar is not None:
            self._bar.update(self._task, advance=1, description=desc)
        elif callable(self.progress):
            self.progress(desc, self.count, self.total)

    def __exit__(self, *exc):
        if self._bar is not None:
            self._bar.__exit__(*exc)
        return False
