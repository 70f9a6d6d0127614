"""A sweep's folder: one part file per finished case, the manifest that guards a resume, the tables.

``OUT/parts/<id>.json`` is written the moment a case is done (to a temporary file, then
renamed, so a part is whole or absent); ``OUT/sweep.json`` names the spec's cases and the
hash of its base scenario; ``results.csv`` (and ``results.parquet`` with pyarrow) are
rebuilt from the parts as they arrive (at most once a second, and at the end), each
written atomically. A damaged ``sweep.json`` or part is reported (:attr:`SweepStore.notes`,
one line each) and its cases run again; ``OUT/.lock`` (``flock``) keeps a second sweep out
of a folder one is writing to.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import pandas as pd

from ..outputs import atomic_path, write_text
from ..scenario import ScenarioError
from ..study.cases import columns_frame
from .sweep_spec import SweepSpec

__all__ = ["SweepStore"]


class SweepStore:
    """The folder ``out`` of one sweep spec."""

    #: Seconds between two rewrites of the tables while parts arrive.
    TABLE_EVERY_S = 1.0

    def __init__(self, spec: SweepSpec, out: str | Path) -> None:
        self.spec = spec
        self.out = Path(out)
        self.parts = self.out / "parts"
        self.notes: list[str] = []
        self._lock = None
        self._last_tables = 0.0

    def open(self, resume: bool = True) -> dict[str, dict]:
        """Create the folder, take its lock, check the manifest (``resume``) or clear the parts;
        the finished rows by id."""
        self.parts.mkdir(parents=True, exist_ok=True)
        self._take_lock()
        try:
            return self._open(resume)
        except BaseException:
            self.close()
            raise

    def _open(self, resume: bool) -> dict[str, dict]:
        manifest = self.out / "sweep.json"
        trusted = True
        if manifest.exists() and resume:
            try:
                old = json.loads(manifest.read_text(encoding="utf-8"))
                if not isinstance(old, dict):
                    raise ValueError(f"a JSON {type(old).__name__}, not a table")
            except (OSError, UnicodeDecodeError, ValueError) as exc:
                reason = exc.msg if isinstance(exc, json.JSONDecodeError) else str(exc)
                self.notes.append(f"{manifest} is damaged ({reason}): its parts cannot be matched to the base "
                                  "scenario, so every case runs again")
                trusted = False
            else:
                if old.get("base_hash") != self.spec.base_hash:
                    raise ScenarioError(f"resume: the base scenario changed since the sweep in {self.out} started; "
                                        "use --no-resume or another --out")
        if not resume:
            for f in self.parts.glob("*.json"):
                f.unlink()
        write_text(manifest, json.dumps({"name": self.spec.name, "base_hash": self.spec.base_hash,
                                         "n_cases": len(self.spec.cases),
                                         "case_ids": [c.case_id for c in self.spec.cases]}, indent=1))
        return self.read_parts() if trusted else {}

    def _take_lock(self) -> None:
        try:
            import fcntl
        except ImportError:  # pragma: no cover - not POSIX: no lock
            return
        fh = open(self.out / ".lock", "a+")
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.close()
            raise ScenarioError(f"out: another sweep is writing to {self.out}; wait for it or use another --out") \
                from None
        self._lock = fh

    def close(self) -> None:
        """Release the folder's lock."""
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    def read_parts(self) -> dict[str, dict]:
        """Every readable part, by case id; a damaged one is reported in :attr:`notes` and its case runs again."""
        out = {}
        for f in sorted(self.parts.glob("*.json")):
            try:
                row = json.loads(f.read_text(encoding="utf-8"))
                if not isinstance(row, dict) or row.get("case_id") != f.stem:
                    raise ValueError("not a row of this sweep")
            except (OSError, UnicodeDecodeError, ValueError) as exc:
                reason = exc.msg if isinstance(exc, json.JSONDecodeError) else str(exc)
                self.notes.append(f"{f} is damaged ({reason}): its case runs again")
                continue
            out[row["case_id"]] = row
        return out

    def save(self, row: dict[str, Any]) -> None:
        """Write one finished case's row (atomically)."""
        write_text(self.parts / f"{row['case_id']}.json", json.dumps(row, default=str))

    def table(self, done: dict[str, dict]) -> pd.DataFrame:
        """The spec's finished cases in spec order, no tracebacks: the leading columns of every results
        table (:data:`~flexdamp.study.cases.RESULT_COLUMNS`: actuator, nodes, controller, initial, J, ...),
        then the swept scenario parameters (``motor.R_a``, ...), ``case_id`` and the run's own columns
        (``wall_time``, ``error``, ``case_seconds``, ``host``)."""
        from ..study.cases import RESULT_COLUMNS

        rows = [done[c.case_id] for c in self.spec.cases if c.case_id in done]
        df = pd.DataFrame(rows)
        if "traceback" in df:
            df = df.drop(columns="traceback")
        if not df.empty:
            front = [k for k in RESULT_COLUMNS if k in df]
            front += [k for k in self.spec.varied if k in df and k not in front] + ["case_id"]
            df = df[front + [c for c in df.columns if c not in front]]
        return df

    def tables_due(self) -> bool:
        """Whether the tables were last written more than :attr:`TABLE_EVERY_S` ago."""
        return time.monotonic() - self._last_tables >= self.TABLE_EVERY_S

    def _parameters(self, columns) -> dict[str, tuple[str, str]]:
        """``{dotted path: (unit, note)}`` of the columns that are parameters of the base scenario."""
        out = {}
        for c in columns:
            node: Any = self.spec.raw
            for part in str(c).split("."):
                node = node.get(part) if isinstance(node, dict) else None
            if isinstance(node, dict) and "value" in node:
                out[c] = (node.get("unit", ""), node.get("note", ""))
        return out

    def write_tables(self, done: dict[str, dict]) -> tuple[list[Path], str]:
        """``results.csv`` and, with pyarrow, ``results.parquet`` (atomically); the files and a note
        when Parquet is missing."""
        df = self.table(done)
        files = [self.out / "results.csv", self.out / "results_columns.csv"]
        with atomic_path(files[0]) as tmp:
            df.to_csv(tmp, index=False)
        with atomic_path(files[1]) as tmp:  # what each column is, with its unit (a swept one's from the scenario)
            columns_frame(df.columns, self._parameters(df.columns)).to_csv(tmp, index=False)
        note = ""
        try:
            import pyarrow  # noqa: F401

            pq = self.out / "results.parquet"
            with atomic_path(pq) as tmp:
                df.astype({c: "string" for c in df.columns if df[c].dtype == object}).to_parquet(tmp, index=False)
            files.append(pq)
        except ImportError:
            note = "pyarrow is not installed: results.parquet not written (pip install 'flexdamp[parquet]')"
        self._last_tables = time.monotonic()
        return files, note
