"""Rich tables of frequencies, one run's indices, and the comparison with Table 1."""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np
import pandas as pd
from rich.table import Table

__all__ = ["fmt", "frequency_table", "run_table", "compare_table"]


def fmt(v: Any, digits: int = 3) -> str:
    """A number for a table: thousands separators for large values, ``digits`` significant otherwise."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, str):
        return v
    v = float(v)
    if v != 0 and abs(v) < 1e-3:
        return f"{v:.2e}"
    if abs(v) >= 10 ** digits:
        return f"{v:,.0f}"
    return f"{v:.{digits}g}"


def frequency_table(columns: dict[str, Sequence[float]], title: str, caption: str = "") -> Table:
    """One column of natural frequencies (Hz) per configuration, one row per mode."""
    t = Table(title=title, caption=caption or None)
    t.add_column("mode", justify="right")
    for name in columns:
        t.add_column(name, justify="right")
    n = max((len(v) for v in columns.values()), default=0)
    for i in range(n):
        t.add_row(str(i + 1), *[f"{v[i]:.4f}" if i < len(v) else "" for v in columns.values()])
    return t


def run_table(row: dict[str, Any], title: str) -> Table:
    """Indices and diagnostics of one closed-loop run."""
    t = Table(title=title)
    t.add_column("quantity")
    t.add_column("value", justify="right")
    t.add_column("unit")
    sat = row.get("saturated_time")
    lines = [
        ("J (LQR cost, applied voltages)", row["J"], ""),
        ("J_P net (electrical energy)", row["J_P_net"], "J"),
        ("J_P drawn (positive power only)", row["J_P_drawn"], "J"),
        ("J_P absolute (|V i|)", row["J_P_abs"], "J"),
        ("J_D (integral of system energy)", row["J_D"], "J s"),
        ("J_R (copper loss)", row["J_R"], "J"),
        ("E(0)", row["E0"], "J"),
        ("peak voltage", row["peak_voltage"], "V"),
        ("time in saturation (any motor)", sat, "s"),
        ("fraction of run saturated", 100 * row["saturated_fraction"], "%"),
        ("time to 1 % of E(0)", row["time_to_1pct"], "s"),
        ("energy audit (E0-E+J_P-J_R)/E0", row["energy_audit"], ""),
        ("Riccati residual (relative)", row["riccati_residual"], ""),
        ("run ended by", row["ended_by"], ""),
        ("simulated span", row["t_end"], "s"),
        ("integrator", row["integrator"], ""),
        ("wall time", row["wall_time"], "s"),
    ]
    for name, value, unit in lines:
        t.add_row(name, fmt(value, 4), unit)
    return t


def compare_table(df: pd.DataFrame, title: str = "Actuator comparison (ours beside the study's Table 1)") -> Table:
    """Each actuator system x initial condition: our J, J_P, J_D beside Table 1's, with ratios."""
    t = Table(title=title, caption="J_P ratio uses J_P abs; T1 = the study's Table 1; ratio = ours / T1")
    for name in ("actuator", "initial", "J", "J T1", "ratio", "J_P net", "J_P drawn", "J_P abs", "J_P T1", "ratio",
                 "J_D (J s)", "J_D T1", "ratio", "peak V", "sat %", "audit", "ended by"):
        t.add_column(name, justify="left" if name in ("actuator", "initial", "ended by") else "right")
    for _, r in df.iterrows():
        t.add_row(
            r["actuator"] + (f" @{r['nodes']}" if isinstance(r["nodes"], str) and r["nodes"] else ""),
            r["initial"], fmt(r["J"]), fmt(r["J_table1"]), fmt(r["J_ratio"], 2),
            fmt(r["J_P_net"]), fmt(r["J_P_drawn"]), fmt(r["J_P_abs"]), fmt(r["J_P_table1"]), fmt(r["J_P_ratio"], 2),
            fmt(r["J_D"]), fmt(r["J_D_table1"]), fmt(r["J_D_ratio"], 2),
            fmt(r["peak_voltage"]), fmt(100 * r["saturated_fraction"], 2), fmt(r["energy_audit"], 2),
            str(r["ended_by"]),
        )
    return t


def flexible(freqs: np.ndarray, rigid_hz: float = 1e-6) -> tuple[list[float], int]:
    """Frequencies above ``rigid_hz`` (Hz) and the number of rigid-body modes left out."""
    freqs = np.asarray(freqs)
    keep = freqs[freqs >= rigid_hz]
    return [float(f) for f in keep], int(len(freqs) - len(keep))


def damping_table(df, title: str) -> Table:
    """Closed-loop frequency and damping ratio of each beam mode (from :func:`flexdamp.metrics.modal_damping`)."""
    t = Table(title=title)
    for col in ("mode", "locked (Hz)", "open loop (Hz)", "zeta open", "closed loop (Hz)", "zeta closed", "label fit"):
        t.add_column(col, justify="right")
    for r in df.itertuples():
        t.add_row(str(r.mode), f"{r.f_locked_hz:.4g}", f"{r.f_open_hz:.4g}", f"{r.zeta_open:.4f}",
                  f"{r.f_closed_hz:.4g}", f"{r.zeta_closed:.4f}", f"{r.participation:.2f}")
    return t
