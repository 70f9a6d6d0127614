"""A sweep's folder: one part file per finished case, the manifest that guards a resume, the tables.

``OUT/parts/<id>.json`` is written the moment a case is done (to a temporary file, then
renamed, so a part is whole or absent); ``OUT/sweep.json`` names the spec's cases and the
hash of its base scenario; ``results.csv`` (and ``results.parquet`` with pyarrow) are
rebuilt from the parts.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pandas as pd

from ..scenario import ScenarioError
from .sweep_spec import SweepSpec

__all__ = ["SweepStore"]


class SweepStore:
    """The folder ``out`` of one sweep spec."""

    def __init__(self, spec: SweepSpec, out: str | Path) -> None:
        self.spec = spec
        self.out = Path(out)
        self.parts = self.out / "parts"

    def open(self, resume: bool = True) -> dict[str, dict]:
        """Create the folder, check the manifest (``resume``) or clear the parts; the finished rows by id."""
        self.parts.mkdir(parents=True, exist_ok=True)
        manifest = self.out / "sweep.json"
        if manifest.exists() and resume:
            old = json.loads(manifest.read_text())
            if old.get("base_hash") != self.spec.base_hash:
                raise ScenarioError(f"resume: the base scenario changed since the sweep in {self.out} started; "
                                    "use --no-resume or another --out")
        if not resume:
            for f in self.parts.glob("*.json"):
                f.unlink()
        manifest.write_text(json.dumps({"name": self.spec.name, "base_hash": self.spec.base_hash,
                                        "n_cases": len(self.spec.cases),
                                        "case_ids": [c.case_id for c in self.spec.cases]}, indent=1))
        return self.read_parts()

    def read_parts(self) -> dict[str, dict]:
        """Every readable part, by case id (a damaged one is skipped: its case runs again)."""
        out = {}
        for f in sorted(self.parts.glob("*.json")):
            try:
                row = json.loads(f.read_text())
            except (OSError, json.JSONDecodeError):
                continue  # cannot happen with rename, but never trust it
            out[row["case_id"]] = row
        return out

    def save(self, row: dict[str, Any]) -> None:
        """Write one finished case's row (atomically)."""
        tmp = self.parts / f".{row['case_id']}.json.tmp"
        tmp.write_text(json.dumps(row, default=str))
        os.replace(tmp, self.parts / f"{row['case_id']}.json")

    def table(self, done: dict[str, dict]) -> pd.DataFrame:
        """The spec's finished cases in spec order: id and varied parameters first, no tracebacks."""
        rows = [done[c.case_id] for c in self.spec.cases if c.case_id in done]
        df = pd.DataFrame(rows)
        if "traceback" in df:
            df = df.drop(columns="traceback")
        if not df.empty:
            front = ["case_id"] + [k for k in self.spec.varied if k in df]
            df = df[front + [c for c in df.columns if c not in front]]
        return df

    def write_tables(self, done: dict[str, dict]) -> tuple[list[Path], str]:
        """``results.csv`` and, with pyarrow, ``results.parquet``; the files and a note when Parquet is missing."""
        df = self.table(done)
        files = [self.out / "results.csv"]
        df.to_csv(files[0], index=False)
        note = ""
        try:
            import pyarrow  # noqa: F401

            pq = self.out / "results.parquet"
            df.astype({c: "string" for c in df.columns if df[c].dtype == object}).to_parquet(pq, index=False)
            files.append(pq)
        except ImportError:
            note = "pyarrow is not installed: results.parquet not written (pip install 'flexdamp[parquet]')"
        return files, note
