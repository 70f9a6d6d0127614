"""``flexdamp truss``: the Mini-Mast bar by bar beside the study's equivalent beam (issue 18, item 5)."""

from __future__ import annotations

from pathlib import Path

import typer

from ..outputs import atomic_path, check_out_dir, write_text
from ._app import DEFAULT_OUT, InputError, ScenarioOpt, _console, _scenario, app
from .progress import progress_bars


@app.command()
def truss(
    scenario: Path | None = ScenarioOpt,
    indices: bool = typer.Option(False, "--indices", help="Also run the mode-1 proof-mass and reaction-wheel "
                                 "cells on the beam, the beam at the truss's levels and the truss, planar and "
                                 "3-D (ten time-stepped runs: 10-25 s on 2 cores, with a progress bar)."),
    out: Path = typer.Option(DEFAULT_OUT, "--out", "-o", help="Directory for truss.md and the CSVs."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress display (for scripts)."),
) -> None:
    """The truss's beam constants (unit-load cases) and natural frequencies beside the beam model's;
    with --indices, how much the equivalent beam's miss moves the study's mode-1 cells. Writes truss.md,
    truss_equivalent.csv, truss_frequencies.csv (and truss_indices.csv), each CSV's units in <name>_columns.csv."""
    from ..study.cases import write_columns
    from ..study.truss import equivalent_table, frequency_table, index_table, truss_columns, truss_report

    sc = _scenario(scenario)
    if sc.beam_params.boundary.value != "clamped":  # the truss is the Mini-Mast on its base: no free model of it
        raise InputError(f"beam.boundary: the truss comparison is of the clamped Mini-Mast; must be 'clamped' "
                         f"(got {sc.beam_params.boundary.value!r})")
    out = check_out_dir(out)
    tables = {"truss_equivalent.csv": equivalent_table(sc), "truss_frequencies.csv": frequency_table(sc)}
    cells = None
    if indices:
        with progress_bars(quiet) as bars:  # ten time-stepped cells
            cells = index_table(sc, progress=bars.task("truss cells"))
    if cells is not None:
        tables["truss_indices.csv"] = cells.drop(columns=["wall_time"])
    for name, df in tables.items():
        with atomic_path(out / name) as tmp:
            df.to_csv(tmp, index=False)
        write_columns(out / name, truss_columns(name, df.columns))
    write_text(out / "truss.md", truss_report(sc, cells))
    f = tables["truss_frequencies.csv"].set_index(["motion", "mode"])
    _console().print(f"first bending: beam {f.loc[('bending_y', 1), 'beam_model']:.4g} Hz, truss "
                   f"{f.loc[('bending_y', 1), 'truss']:.4g} Hz; torsion: beam {f.loc[('torsion', 1), 'beam_model']:.4g} "
                   f"Hz, truss {f.loc[('torsion', 1), 'truss']:.4g} Hz")
    if cells is not None:  # what the runs computed, as the CSV has it (the wall time aside)
        from rich.table import Table

        from ..study.tables import SHORT, fmt, kind_legend

        t = Table(title="Mode-1 cells: the beam, the beam at the truss's levels, the truss (LQR, voltage limit)",
                  caption=f"{kind_legend(cells['actuator'])}; J (-), J_P_abs (J), J_D (J s); truss_indices.csv "
                          "has every digit")
        for c in ("actuator", "model", "nodes", "f1 locked (Hz)", "J", "J_P_abs", "J_D"):
            t.add_column(c, justify="left" if c in ("actuator", "model", "nodes") else "right")
        for r in cells.itertuples():
            t.add_row(SHORT.get(r.actuator, r.actuator), r.model, str(r.nodes), f"{r.f1_locked_hz:.4g}", fmt(r.J, 4),
                      fmt(r.J_P_abs, 4), fmt(r.J_D, 4))
        _console().print(t)
    _console().print(f"wrote {out / 'truss.md'}, " + ", ".join(str(out / n) for n in tables)
                     + " (each beside its <name>_columns.csv: units)")
