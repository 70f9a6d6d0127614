"""How a sampled controller degrades with its rate: ``J``, ``J_P`` (absolute) and ``J_D`` per actuator
against the continuous loop, and the lowest rate that keeps ``J_D`` within a tolerance of continuous."""

from __future__ import annotations

from typing import Any, Callable, Iterable

import numpy as np
import pandas as pd

from ..scenario import Scenario
from ..simulate.api import indices_out_dt
from ..simulate.sampled import sampled_margin
from ..study.cases import prepare, run_case

__all__ = ["RATES", "sample_rate_table", "lowest_safe_rate"]

#: The rates (Hz) tried by default, highest first.
RATES = (2000.0, 1000.0, 500.0, 300.0, 200.0, 100.0, 50.0, 20.0)


def sample_rate_table(scenario: Scenario, rates: Iterable[float] = RATES, *, delay: bool = False,
                      initial: str = "mode1", kinds: Iterable[str] | None = None, t_max: float = 60.0,
                      progress: Callable[[str, int, int], None] | None = None) -> pd.DataFrame:
    """One row per (actuator, rate), and one per actuator at ``rate = inf`` (continuous): ``J``,
    ``J_P_abs``, ``J_D``, their ratios to the continuous loop's (``J_vs_continuous``, ``J_P_abs_vs_continuous``,
    ``J_D_vs_continuous``: not the ``*_ratio`` columns of the results tables, which are ours / Table 1), whether the indices are complete (the run
    reached the set where it cannot saturate again within ``t_max``, so the rest is exact), the
    stability margin of the unsaturated sampled loop (1/s, :func:`~flexdamp.simulate.sampled.sampled_margin`;
    the continuous loop's ``-max Re lambda`` on the ``inf`` row) and the wall time (s). A rate whose
    linear loop is unstable is not run (its saturated run could only chatter at the limits) and, like
    a run that diverges or does not settle, gets ``J_D_vs_continuous = inf`` and a note saying which."""
    rates = sorted((float(r) for r in rates), reverse=True)
    cases = [c for c in scenario.cases() if kinds is None or c.actuator in set(kinds)]
    rows: list[dict[str, Any]] = []
    total, done = len(cases) * (len(rates) + 1), 0
    out_dt = indices_out_dt(t_max, scenario.simulation.out_dt.value)  # the rows are indices: no time series kept
    for case in cases:
        prepared = prepare(scenario, case.actuator, case.nodes)
        ref = run_case(scenario, case.actuator, case.nodes, initial, prepared=prepared, t_max=t_max,
                       out_dt=out_dt)
        base = ref.result.indices
        plant, design = prepared
        # where the units sit and what drove them, as every results table names them (a key to join on)
        key = {"actuator": case.actuator, "nodes": ref.row["nodes"], "controller": ref.row["controller"]}
        start = len(rows)
        rows.append(_row(case.actuator, np.inf, ref, base) | {"stability_margin": design.stability_margin})
        done += 1
        for f in rates:
            margin = sampled_margin(plant.A, plant.B, design.K, f, delay)
            if margin <= 0:
                rows.append(_not_run(case.actuator, f, margin, "unstable sampled loop (not run)"))
                done += 1
                if progress:
                    progress(f"{case.actuator} {f:g} Hz", done, total)
                continue
            try:
                res = run_case(scenario, case.actuator, case.nodes, initial, prepared=prepared, t_max=t_max,
                               sample_rate=f, delay=delay, out_dt=out_dt)
                rows.append(_row(case.actuator, f, res, base) | {"stability_margin": margin})
            except ArithmeticError:
                rows.append(_not_run(case.actuator, f, margin, "diverged"))
            done += 1
            if progress:
                progress(f"{case.actuator} {f:g} Hz", done, total)
        rows[start:] = [key | r for r in rows[start:]]
    return pd.DataFrame(rows)


def _not_run(kind: str, rate: float, margin: float, note: str) -> dict[str, Any]:
    """The row of a rate with no indices (its loop unstable, or its run diverged): infinite ratios."""
    return {"actuator": kind, "rate_hz": rate, "complete": False, "J_P_abs_complete": False, "J_vs_continuous": np.inf,
            "J_P_abs_vs_continuous": np.inf, "J_D_vs_continuous": np.inf, "stability_margin": margin, "notes": note}


def _row(kind: str, rate: float, res, base) -> dict[str, Any]:
    i = res.result.indices
    ok = res.result.tail_added
    abs_ok = ok and not res.result.abs_power_bounded  # the tail makes J and J_D exact, J_P_abs only a lower bound
    inf = np.inf
    note = "" if ok else "did not settle (indices truncated)"
    if ok and not abs_ok:
        note = "J_P_abs a lower bound (energy left at t_max: its remainder one-sided); J, J_D exact"
    return {"actuator": kind, "rate_hz": rate, "J": i.J, "J_P_abs": i.J_P_abs, "J_D": i.J_D,
            "J_vs_continuous": i.J / base.J if ok else inf, "J_P_abs_vs_continuous": i.J_P_abs / base.J_P_abs if ok else inf,
            "J_D_vs_continuous": i.J_D / base.J_D if ok else inf, "complete": ok, "J_P_abs_complete": abs_ok,
            "peak_voltage": float(np.max(res.result.peak_voltage)), "wall_time": res.row["wall_time"],
            "notes": note}


def lowest_safe_rate(table: pd.DataFrame, tolerance: float = 0.10) -> dict[str, float | None]:
    """Per actuator, the lowest tried rate (Hz) at and above which every tried rate keeps ``J_D`` within
    ``tolerance`` of continuous (``None``: not even the highest)."""
    out: dict[str, float | None] = {}
    for kind, g in table[np.isfinite(table["rate_hz"])].groupby("actuator", sort=False):
        g = g.sort_values("rate_hz", ascending=False)
        safe = None
        for f, r in zip(g["rate_hz"], g["J_D_vs_continuous"]):
            if not abs(r - 1) <= tolerance:
                break
            safe = float(f)
        out[kind] = safe
    return out
