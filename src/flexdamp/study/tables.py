"""Rich tables of frequencies, one run's indices, and the comparison with Table 1."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any, Callable, Sequence

import numpy as np
from rich.table import Table

__all__ = ["fmt", "frequency_table", "run_table", "compare_table", "narrowest_fit", "compact_to_fit"]

if TYPE_CHECKING:  # pandas is imported where a table is read (the CLI starts 0.2 s faster)
    import pandas as pd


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


def frequency_table(columns: dict[str, Sequence[float]], title: str, caption: str = "",
                    width: int | None = None) -> Table:
    """One column of natural frequencies (Hz) per configuration, one row per mode.

    Four significant digits and headers in words (they wrap at spaces; the study's actuators by their
    :data:`SHORT` names, :func:`kind_legend` in ``caption``): the study's nine configurations fit 100
    columns drawn in full, 80 compact (:func:`compact_to_fit` for ``width``); a number never folds. The
    CSV keeps every digit and the whole names.
    """
    t = Table(title=title, caption=caption or None)
    t.add_column("mode", justify="right", no_wrap=True)
    for name in columns:
        kind, sep, rest = name.partition("@") if "@" in name else name.partition(" ")
        head = SHORT.get(kind, kind) + sep + rest  # the study's actuators by their short names (the caller's legend)
        # headers fold rather than cut: a narrow terminal splits a long word, never hides it
        t.add_column(head.replace("_", " ").replace("@", " at "), justify="right", overflow="fold")
    n = max((len(v) for v in columns.values()), default=0)
    for i in range(n):
        t.add_row(str(i + 1), *[f"{v[i]:#.4g}" if i < len(v) else "" for v in columns.values()])
    return compact_to_fit(t, width)


def audit_label(row: dict[str, Any]) -> str:
    """The energy audit's formula with the terms this run has (:func:`flexdamp.metrics.energy_audit`)."""
    work = row.get("J_W") is not None
    terms = "E0-E+J_P_net" + ("+J_W" if work else "") + "-J_R" + "".join(
        f"-{k}" for k in ("J_S", "J_stop") if row.get(k) is not None)
    return f"({terms})/{'(E0+|J_W|)' if work else 'E0'}"


def _ended(row: dict[str, Any]) -> str:
    """How a run ended, and for one cut by its time limit whether its indices run to t = inf (the exact tail
    added) or stop at t_end (``ended_with_tail``; unknown: as the row says)."""
    tail = row.get("ended_with_tail")
    if row["ended_by"] != "time_limit" or tail is None:
        return row["ended_by"]
    return row["ended_by"] + (" + exact tail" if tail else " (indices to t_end)")


def run_table(row: dict[str, Any], title: str) -> Table:
    """Indices and diagnostics of one closed-loop run; ``J_S`` (structural dissipation) and ``J_stop``
    (end stops) where the run has them, and the energy audit named by the terms it balances."""
    t = Table(title=title)
    t.add_column("quantity")
    t.add_column("value", justify="right")
    t.add_column("unit")
    from .cases import COLUMNS  # the units: the results tables' one dictionary (here: brief labels)

    extra = [(k, name) for k, name in (("J_S", "J_S (structural dissipation)"),
                                       ("J_stop", "J_stop (taken by the end stops)")) if row.get(k) is not None]
    labelled = [
        ("J", "J (LQR cost, applied voltages)"),
        ("J_P_net", "J_P_net (int sum V i dt)"),
        ("J_P_drawn", "J_P_drawn (each motor's positive power)"),
        ("J_P_abs", "J_P_abs (int sum |V i| dt)"),
        ("J_D", "J_D (integral of system energy)"),
        ("J_R", "J_R (copper loss)"),
        *extra,
        ("E0", "E(0)"),
        ("peak_voltage", "peak voltage"),
        ("peak_current", "peak current (any motor)"),
        ("saturated_time", "saturated time (any motor held at a limit)"),
        ("time_to_1pct", "time to 1 % of E(0)"),
        ("energy_audit", f"energy audit {audit_label(row)}"),
        ("riccati_residual", "Riccati residual (relative)"),
        ("ended_by", "run ended by"),
        ("t_end", "simulated span"),
        ("integrator", "integrator"),
        ("wall_time", "wall time"),
    ]
    lines = [(name, _ended(row) if key == "ended_by" else row.get(key), COLUMNS[key][0]) for key, name in labelled]
    for name, value, unit in lines:
        t.add_row(name, fmt(value, 4), unit)
    if row.get("notes"):  # what qualifies the numbers (indices truncated at t_end, a hand-over) goes with them
        t.caption = "About these numbers: " + row["notes"]
    return t


#: Short names of the study's actuators in terminal tables (a legend goes with the table).
SHORT = {"proof_mass": "PM", "reaction_wheel": "RW", "planar_truss": "PT", "planar_truss_proof_mass": "PTPM"}


def kind_legend(kinds) -> str:
    """``"PM proof mass; RW reaction wheel"``: the legend of the short names a table shows for ``kinds``
    (those without a short name are shown whole and left out of it)."""
    return "; ".join(f"{SHORT[k]} {_display(k)}" for k in dict.fromkeys(kinds) if k in SHORT)


def _display(kind: str) -> str:
    from ..actuators import display_name

    try:
        return display_name(kind)
    except (KeyError, ValueError):
        return kind


def narrowest_fit(build: Callable[[tuple[str, ...]], Table], optional: Sequence[Sequence[str]],
                  width: int | None) -> tuple[Table, tuple[str, ...]]:
    """``build(left_out)``, leaving out the ``optional`` column groups in turn while it is wider than
    ``width`` (a terminal's columns): a number is never cut or split across lines. Returns the table
    and the columns left out (``width=None``: the whole table)."""
    from rich.console import Console
    from rich.measure import Measurement

    left: tuple[str, ...] = ()
    t = build(left)
    if width is None:
        return t, left
    c = Console(width=1000)
    for group in optional:
        if Measurement.get(c, c.options, t).maximum <= width:
            break
        left += tuple(group)
        t = build(left)
    return t, left


def compact_to_fit(t: Table, width: int | None) -> Table:
    """``t`` laid out within ``width`` (a terminal's columns; ``None``: as built) without cutting a word or
    a number: drawn compact (a rule under the header, one space between columns) where it does not fit
    drawn in full, and each column given at least its longest word, the rest shared out by what each
    would wrap. A terminal of 80 columns then shows each number whole, as 100 do drawn in full. Rich
    alone would shrink the widest columns below their longest word (``J_P_dr…``); a table too wide even
    so is left to the caller, who leaves columns out (:func:`narrowest_fit`)."""
    from rich import box
    from rich.console import Console
    from rich.measure import Measurement

    if width is None:
        return t
    c = Console(width=1000)

    def ranges() -> tuple[list[int], list[int], int]:
        """Each column's narrowest and widest content (cells and header), and what borders and padding take."""
        m = [[Measurement.get(c, c.options, x) for x in [col.header, *col.cells]] for col in t.columns]
        hi = [min(max(r.maximum for r in ms), col.max_width or 1000) for ms, col in zip(m, t.columns)]
        lo = [h if col.no_wrap else min(max(r.minimum for r in ms), h) for ms, col, h in zip(m, t.columns, hi)]
        return lo, hi, Measurement.get(c, c.options, t).maximum - sum(hi)

    lo, hi, frame = ranges()
    if sum(hi) + frame <= width:
        return t
    if sum(lo) + frame > width:
        t.box, t.padding, t.pad_edge, t.collapse_padding = box.SIMPLE_HEAD, (0, 1), False, True
        t.title_justify = t.caption_justify = "left"
        lo, hi, frame = ranges()
        if sum(hi) + frame <= width:
            return t
    spare, want = width - frame - sum(lo), [h - low for h, low in zip(hi, lo)]
    if spare < 0:
        return t
    for col, low, w in zip(t.columns, lo, want):
        col.width = low + spare * w // sum(want)
    return t


def compare_table(df: pd.DataFrame, title: str = "Actuators beside the study's Table 1 (T1, LQR)",
                  width: int | None = None) -> Table:
    """Each actuator system x initial condition: J, J_P_abs, J_D beside Table 1's with ratios (fits 100 columns).

    Narrower than the table (``width``, a terminal's columns), the three ratio columns are left
    out, then Table 1's own and the saturated time, and the caption says so: a number is never cut
    short. The other columns of :data:`~flexdamp.study.cases.RESULT_COLUMNS` are in the CSV.
    """
    return narrowest_fit(lambda left: _compare_table(df, title, left), [("ratio",), ("T1",), ("sat",)], width)[0]


def _compare_table(df: pd.DataFrame, title: str, left: tuple[str, ...] = ()) -> Table:
    import pandas as pd  # loaded already: df is a DataFrame

    from rich import box

    ratios, table1, sat = "ratio" not in left, "T1" not in left, "sat" not in left
    ctrls = list(dict.fromkeys(df["controller"])) if "controller" in df else []
    kinds = list(dict.fromkeys(df["actuator"]))
    gone = {"ratio": "the ratios to T1", "T1": "T1's values", "sat": "the saturated time"}
    first = ("ratio = ours / T1 (J_P: J_P_abs)" if ratios else "J_P: J_P_abs") + \
        ("" if not left else f"; left out at this width: {', '.join(gone[k] for k in left)}")
    t = Table(title=title, box=box.SIMPLE_HEAD, padding=(0, 0), pad_edge=False, title_justify="left",
              collapse_padding=True,
              caption=(f"{kind_legend(kinds)}.\n" if kind_legend(kinds) else "") + f"{first}; J_P_abs in J" + ("; sat = saturated time (s)" if sat else "")
                      + "; every column (J_P_net, J_P_drawn, peak voltage, energy audit, ...) is in the CSV",
              caption_justify="left")
    ratio = ["ratio"] if ratios else []
    t1 = ["T1"] if table1 else []
    names = ["actuator"] + (["ctrl"] if len(ctrls) > 1 else []) + ["initial", "J", *t1, *ratio, "J_P_abs", *t1,
                                                                   *ratio, "J_D (J s)", *t1, *ratio] + \
        (["sat (s)"] if sat else [])
    for name in names:
        t.add_column(name, justify="left" if name in ("actuator", "ctrl", "initial") else "right")
    for _, r in df.iterrows():
        cells = [SHORT.get(r["actuator"], r["actuator"])]
        if len(ctrls) > 1:
            cells.append({"lqr": "LQR", "energy_lqr": "E-LQR"}.get(r["controller"], r["controller"]))
        cells.append(r["initial"])
        for ours, t1col, rat in (("J", "J_table1", "J_ratio"), ("J_P_abs", "J_P_table1", "J_P_abs_ratio"),
                                 ("J_D", "J_D_table1", "J_D_ratio")):
            cells += [fmt(r[ours])] + ([fmt(r[t1col])] if table1 else []) + ([fmt(r[rat], 2)] if ratios else [])
        if sat:  # significant digits: 1.1e-4 s at the limit is not 'never saturated'
            cells.append("-" if pd.isna(r["saturated_time"]) else fmt(r["saturated_time"], 2))
        t.add_row(*cells)
    return t


def flexible(freqs: np.ndarray, rigid_hz: float = 1e-6) -> tuple[list[float], int]:
    """Frequencies above ``rigid_hz`` (Hz) and the number of rigid-body modes left out."""
    freqs = np.asarray(freqs)
    keep = freqs[freqs >= rigid_hz]
    return [float(f) for f in keep], int(len(freqs) - len(keep))


def damping_table(df, title: str, width: int | None = None, csv: str | None = None) -> Table:
    """Closed-loop frequency and damping ratio of each beam mode (from :func:`flexdamp.metrics.modal_damping`).

    The columns are damping.csv's, in words; the caption defines the participation and the bending ratio and says how
    a real (overdamped) eigenvalue shows. Narrower than the table (``width``), the locked and then
    the open-loop columns are left out, and the caption says so.
    """
    cols = {"mode": lambda r: str(r.mode), "locked (Hz)": lambda r: f"{r.f_locked_hz:.4g}",
            "open loop (Hz)": lambda r: f"{r.f_open_hz:.4g}", "zeta open": lambda r: fmt(r.zeta_open),
            "closed loop (Hz)": lambda r: f"{r.f_closed_hz:.4g}", "zeta closed": lambda r: fmt(r.zeta_closed),
            "participation": lambda r: f"{r.participation:.2f}",
            "bending": lambda r: f"{r.bending_ratio:.2g}"}

    def build(left: tuple[str, ...]) -> Table:
        where = f"{csv} has every column" if csv else "-o DIR writes damping.csv with every column"
        gone = f" Left out at this width: {', '.join(left)} ({where})." if left else ""
        t = Table(title=title, caption="participation: the share of the closed-loop eigenvector's beam deflection "
                  "in the locked mode it is labelled by (mass-weighted; 1 = that mode alone). bending: its strain "
                  "energy over what that mode stores at the same deflection (about 1 for a bending mode, somewhat above where "
                  "actuator masses ride on the beam; near 0, a rigid motion that only resembles the mode's shape). A real eigenvalue "
                  "(overdamped) shows zeta = 1 and |lambda|/2pi as its Hz." + gone, caption_justify="left")
        shown = [c for c in cols if c not in left]
        for col in shown:
            t.add_column(col, justify="right")
        for r in df.itertuples():
            t.add_row(*[cols[c](r) for c in shown])
        return t

    return narrowest_fit(build, [("locked (Hz)",), ("zeta open",), ("open loop (Hz)",)], width)[0]
