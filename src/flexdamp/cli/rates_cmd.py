"""``flexdamp rates``: how a sampled (digital) LQR degrades with its rate, and the lowest safe rate (issue 17)."""

from __future__ import annotations

import math
from pathlib import Path

import typer

from ..outputs import atomic_path, check_out_dir
from ._app import DEFAULT_OUT, InputError, ScenarioOpt, _console, _scenario, app
from .progress import progress_bars


def _rates(text: str | None) -> tuple[float, ...] | None:
    if text is None:
        return None
    out = []
    for part in text.split(","):
        try:
            f = float(part)
        except ValueError:
            f = math.nan
        if not (math.isfinite(f) and 0 < f <= 1e6):
            raise InputError(f"rates: each rate must be a number in (0, 1e6] Hz, got {part.strip()!r}")
        out.append(f)
    return tuple(dict.fromkeys(out))  # a rate given twice runs once


@app.command()
def rates(
    scenario: Path | None = ScenarioOpt,
    actuator: list[str] | None = typer.Option(None, "--actuator", "-a", help="Only this type (repeatable); "
                                                 "default every study case."),
    rate_list: str | None = typer.Option(None, "--rates", help="Sample rates (Hz), e.g. 1000,200,50 (default "
                                         "2000,1000,500,300,200,100,50,20)."),
    delay: bool = typer.Option(False, "--delay", help="A one-sample computational delay."),
    initial: str = typer.Option("mode1", "--initial", "-i", help="Initial condition: mode1, mode2, mode3 or all."),
    tolerance: float = typer.Option(0.10, "--tolerance", help="The safe rate keeps J_D within this fraction of "
                                    "the continuous loop's (0.10: 10 %)."),
    t_max: float = typer.Option(60.0, "--t-max", help="Longest run (s); a run that has not settled by then is "
                                "reported as not settled."),
    out: Path = typer.Option(DEFAULT_OUT, "--out", "-o", help="Directory for rates.csv and rates.png."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
) -> None:
    """The study's LQR run sampled (zero-order hold, exact between samples) at each rate beside the
    continuous loop: J, J_P_abs and J_D and their ratios to continuous per actuator, and the lowest rate
    at and above which J_D stays within --tolerance. Writes rates.csv (its columns in rates_columns.csv) and rates.png."""
    from ..explore.sampling import RATES, lowest_safe_rate, sample_rate_table
    from ..study import plots
    from ..study.cases import columns_frame, write_columns

    sc = _scenario(scenario)
    chosen = _rates(rate_list) or RATES
    if not (math.isfinite(tolerance) and 0 < tolerance < 1):
        raise InputError(f"tolerance: must be a fraction in (0, 1), got {tolerance:g}")
    if not (math.isfinite(t_max) and t_max > 0):
        raise InputError(f"t-max: must be a number > 0 s, got {t_max:g}")
    if initial not in ("mode1", "mode2", "mode3", "all"):
        raise InputError(f"initial: must be mode1, mode2, mode3 or all, got {initial!r}")
    kinds = {c.actuator for c in sc.cases()}
    for a in actuator or []:
        if a not in kinds:
            raise InputError(f"actuator: {a!r} is not a case of the scenario; choose from {', '.join(sorted(kinds))}")
    out = check_out_dir(out)
    with progress_bars(quiet) as bars:
        table = sample_rate_table(sc, chosen, delay=delay, initial=initial, kinds=actuator or None, t_max=t_max,
                                  progress=bars.task("rates"))
    with atomic_path(out / "rates.csv") as tmp:  # the numbers first: a plot failing later keeps them
        table.to_csv(tmp, index=False)
    write_columns(out / "rates.csv", columns_frame(table.columns))
    safe = lowest_safe_rate(table, tolerance)
    png = plots.plot_sample_rates(out / "rates.png", table, tolerance,
                                  f"Sampled LQR against continuous ({initial}{', one-sample delay' if delay else ''})")
    _print(table, safe, tolerance)
    _console().print(f"wrote {out / 'rates.csv'} ({len(table)} rows), {out / 'rates_columns.csv'}, {png}")


def _print(table, safe: dict, tolerance: float) -> None:
    from rich.table import Table

    from ..study.tables import SHORT, compact_to_fit, kind_legend

    kinds = list(dict.fromkeys(table["actuator"]))
    # short names and a one-letter mark keep a column per rate within 100 columns (rates.csv has every word)
    t = Table(title="J_D / J_D(continuous) per sample rate (Hz)",
              caption=f"U: the linear sampled loop is unstable (not run); -: diverged or not settled; "
                      f"{kind_legend(kinds)}")
    rates = sorted({r for r in table["rate_hz"] if math.isfinite(r)}, reverse=True)
    t.add_column("actuator", no_wrap=True)
    for r in rates:
        t.add_column(f"{r:g}", justify="right", no_wrap=True)
    t.add_column("lowest safe", justify="right")
    for kind, g in table.groupby("actuator", sort=False):
        by = dict(zip(g["rate_hz"], g["J_D_vs_continuous"]))
        unstable = set(g.loc[g["stability_margin"] <= 0, "rate_hz"])
        cells = [f"{by[r]:.3f}" if r in by and math.isfinite(by[r]) else "U" if r in unstable else "-"
                 for r in rates]
        none = "none (U at every rate)" if unstable >= set(rates) else "none tried"
        t.add_row(SHORT.get(kind, kind), *cells, none if safe.get(kind) is None else f"{safe[kind]:g} Hz")
    con = _console()
    con.print(compact_to_fit(t, con.width))
    _console().print(f"lowest safe rate: the lowest tried rate at and above which every tried rate keeps J_D "
                     f"within {100 * tolerance:g} % of continuous")
