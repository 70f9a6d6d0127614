"""One sweep case, run anywhere (this process, a local worker, a Dask worker), and its table row."""

from __future__ import annotations

import os
import time
import traceback
from typing import Any

from ..scenario import scenario_from_dict
from .pool import limit_blas_threads
from .sweep_spec import SPECIAL_KEYS, SweepCase

__all__ = ["run_one", "case_row"]


def _clean(v: Any) -> Any:
    if hasattr(v, "item"):  # NumPy scalars: plain JSON numbers in the parts
        v = v.item()
    return v


def run_one(raw: dict, params: dict[str, Any]) -> dict[str, Any]:
    """Run one case (in any process or on any Dask worker): a flat result row, never raises.

    Each case runs :func:`flexdamp.study.run_case` (the same simulation, saturation and
    indices as ``flexdamp simulate``). ``error`` is empty on success, else ``Type: message``.
    """
    from ..study.cases import ROW_COLUMNS, nodes_used, prepare, run_case

    case = SweepCase("", params, "")
    t0 = time.perf_counter()
    out: dict[str, Any] = {}
    try:
        with limit_blas_threads(1):
            sc = scenario_from_dict(raw, case.overrides(raw))
            kind, controller = params["actuator"], params.get("controller")
            prepared = prepare(sc, kind, params.get("nodes") or None, controller=controller)
            # the row names the nodes used (the study case's, or the class's place) as compare.csv does
            nodes = nodes_used(params.get("nodes"), prepared[0])
            res = run_case(sc, kind, nodes, str(params["initial"]), prepared=prepared, controller=controller)
        out = {k: _clean(v) for k, v in res.row.items()}
        out["error"] = ""
    except Exception as exc:  # recorded, the sweep goes on
        out = {k: None for k in ROW_COLUMNS}
        out["error"] = f"{type(exc).__name__}: {' '.join(str(exc).split())}"
        out["traceback"] = traceback.format_exc(limit=4)
    out["case_seconds"] = time.perf_counter() - t0
    out["host"] = os.uname().nodename
    return out


def case_row(case: SweepCase, result: dict[str, Any]) -> dict[str, Any]:
    """The table row of a finished case: its id, its parameters, then :func:`run_one`'s result."""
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
