"""``flexdamp frequency``: Bode magnitude and phase from a disturbance to a response, open and closed loop."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import typer

from ..outputs import atomic_path, check_out_dir
from ._app import (
    DEFAULT_OUT,
    InputError,
    ScenarioOpt,
    _console,
    _beam_node,
    _full_state,
    _nodes,
    _positive,
    _scenario,
    app,
)
from .progress import progress_bars

#: A study-layer field name -> the option that sets it (error lines name the option).
_OPTION = {"disturbance_node": "disturbance-node", "load": "disturbance-load", "response": "response",
           "f_min": "f-min", "f_max": "f-max", "points": "points"}


@contextmanager
def _named() -> Iterator[None]:
    """Errors about a :class:`~flexdamp.study.frequency.FrequencySpec` field name its option."""
    try:
        yield
    except ValueError as exc:
        field, sep, msg = str(exc).partition(": ")
        if sep and field in _OPTION:
            raise InputError(f"{_OPTION[field]}: {msg}") from None
        raise


@app.command()
def frequency(
    scenario: Path | None = ScenarioOpt,
    actuator: list[str] | None = typer.Option(None, "--actuator", "-a",
                                                 help="Only this type (repeatable); default every study case."),
    nodes: str | None = typer.Option(None, "--nodes", "-n", help="Beam nodes of the one --actuator, e.g. 2,3,4."),
    controller: list[str] | None = typer.Option(None, "--controller", "-c",
                                                   help="Closed loop by lqr and/or energy_lqr (repeatable; default both)."),
    disturbance_node: str | None = typer.Option(None, "--disturbance-node",
                                                help="Beam node of the disturbance, or 'tip' (default the "
                                                "scenario's [disturbance] node: tip)."),
    disturbance_load: str | None = typer.Option(None, "--disturbance-load",
                                                help="force (lateral, N) or moment (N m) at that node (default "
                                                "the scenario's [disturbance] load: force)."),
    response: str = typer.Option("tip", "--response", "-r",
                                 help="Response signal: tip (displacement, m), beam.y3, beam.beta4, "
                                 "proof_mass[1].x, d(beam.y4)/dt, proof_mass[1].motor.i, ..."),
    f_min: float = typer.Option(0.05, "--f-min", help="Lowest frequency (Hz)."),
    f_max: float = typer.Option(100.0, "--f-max", help="Highest frequency (Hz)."),
    points: int = typer.Option(400, "--points", help="Log-spaced frequencies (the modes' own are added)."),
    magnitude: str = typer.Option("dB", "--magnitude", help="dB (re 1 unit) or log (the magnitude on a log axis)."),
    out: Path = typer.Option(DEFAULT_OUT, "--out", "-o", help="Directory for frequency.csv and frequency.png."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
) -> None:
    """Frequency response (Bode) from a disturbance to a response, open loop (V = 0) and closed loop
    (unsaturated LQR / energy LQR), per actuator system; writes frequency.csv and frequency.png."""
    from ..study import plots
    from ..study.frequency import FrequencySpec, frequency_study

    sc = _scenario(scenario)
    # where the load sits is the scenario's [disturbance] unless an option says otherwise (its amplitude and
    # kind do not matter: the response is per unit load)
    node_field = "disturbance.node" if disturbance_node is None else "disturbance-node"
    disturbance_node = str(sc.disturbance.node.value) if disturbance_node is None else disturbance_node
    disturbance_load = sc.disturbance.load.value if disturbance_load is None else disturbance_load
    for c in controller or []:  # the closed loop is A - B K: the full-state controllers only (a compensator has no K)
        _full_state(c)
    if disturbance_load not in ("force", "moment"):
        raise InputError(f"disturbance-load: must be force or moment (got {disturbance_load!r})")
    if magnitude not in ("dB", "log"):
        raise InputError(f"magnitude: must be dB or log (got {magnitude!r})")
    _positive("f-min", f_min, "Hz")
    _positive("f-max", f_max, "Hz")
    node_list = _nodes(nodes)
    if node_list is not None and len(actuator or []) != 1:
        raise InputError("nodes: give exactly one --actuator with --nodes")
    where = _beam_node(disturbance_node, node_field, sc.beam().n_elements, sc.beam_params.boundary.value)
    with _named():
        spec = FrequencySpec(where, disturbance_load, response, f_min, f_max, points)
    check_out_dir(out)
    with progress_bars(quiet) as bars, _named():
        res = frequency_study(sc, spec, kinds=actuator or None, nodes=node_list,
                              controllers=list(dict.fromkeys(controller)) if controller else None,
                              progress=bars.task("frequency"))
    csv = out / "frequency.csv"
    with atomic_path(csv) as tmp:  # the numbers first: a plot failing later keeps them
        res.table.to_csv(tmp, index=False)
    peaks = out / "mode_peaks.csv"
    with atomic_path(peaks) as tmp:
        res.peaks.to_csv(tmp, index=False)
    from ..study.cases import columns_frame, write_columns
    from ..study.frequency import FREQUENCY_UNITS

    for table, path in ((res.table, csv), (res.peaks, peaks)):
        write_columns(path, columns_frame(table.columns, own=FREQUENCY_UNITS))
    unit = res.table["unit"].iloc[0]
    title = f"Frequency response: {spec.describe()} to {response} ({unit})"
    png = plots.plot_frequency_response(out / "frequency.png", res.table, res.natural, title, magnitude)
    _summary(res)
    _mode_summary(res)
    if sc.beam_params.boundary.value == "free":  # what the curves leave out
        from ..study.report import FREE_BEAM_RESPONSE

        _console().print(FREE_BEAM_RESPONSE)
    _console().print(f"wrote {csv} ({len(res.table)} rows), {peaks} ({len(res.peaks)} rows), each with its "
                     f"<name>_columns.csv (units), {png}")


def _summary(res) -> None:
    """Per curve: the peak magnitude and its frequency, and the lowest frequency's magnitude."""
    from rich.table import Table

    from ..study.tables import SHORT, compact_to_fit, kind_legend

    t = Table(title=f"Peak of each curve ({res.table['unit'].iloc[0]})",
              caption=kind_legend(res.table["actuator"]) or None)
    for h in ("actuator", "nodes", "loop", "peak |G|", "at (Hz)", f"|G| at {res.spec.f_min:g} Hz"):
        t.add_column(h, justify="left" if h in ("actuator", "nodes", "loop") else "right")
    for (kind, nodes, loop, ctrl), c in res.table.groupby(["actuator", "nodes", "loop", "controller"], sort=False):
        k = int(c["magnitude"].to_numpy().argmax())
        t.add_row(SHORT.get(kind, kind), nodes, loop if loop == "open" else f"closed, {ctrl}",
                  f"{c['magnitude'].iloc[k]:.4g}", f"{c['frequency_hz'].iloc[k]:.4g}", f"{c['magnitude'].iloc[0]:.4g}")
    con = _console()
    con.print(compact_to_fit(t, con.width))


def _mode_summary(res) -> None:
    """Each mode's peak reduction (dB) per system and controller (:func:`~flexdamp.study.frequency.mode_peaks`);
    narrower than the terminal, the highest modes are left out (mode_peaks.csv has them all)."""
    from rich.table import Table

    from ..study.tables import SHORT, compact_to_fit, kind_legend, narrowest_fit

    if res.peaks is None or not len(res.peaks):
        return
    modes = sorted(int(k) for k in res.peaks["mode"].unique())
    rows = []
    for (kind, nodes, ctrl), c in res.peaks.groupby(["actuator", "nodes", "controller"], sort=False):
        by = {int(r.mode): _dB_cell(r.peak_reduction_dB, r.closed_peak_at_edge or r.open_peak_at_edge)
              for r in c.itertuples()}
        rows.append((SHORT.get(kind, kind), nodes, ctrl, by))
    con = _console()

    def build(left: tuple[str, ...]) -> Table:
        shown = [k for k in modes if f"mode {k}" not in left]
        gone = f"; left out at this width: modes {shown[-1] + 1}-{modes[-1]} (in mode_peaks.csv)" if left else ""
        t = Table(title="Peak reduction of each open-loop mode, 20 log10(open / closed) in its band (dB; * = at a "
                        "band edge, no peak inside)",
                  caption=((kind_legend(res.peaks["actuator"]) or "") + gone).lstrip("; ") or None)
        for h in ["actuator", "nodes", "controller"] + [f"mode {k}" for k in shown]:
            t.add_column(h, justify="left" if not h.startswith("mode") else "right")
        for short, nodes, ctrl, by in rows:
            t.add_row(short, nodes, ctrl, *[by.get(k, "-") for k in shown])
        return compact_to_fit(t, con.width)

    # the highest modes go first: the lowest carry the energy
    con.print(narrowest_fit(build, [(f"mode {k}",) for k in reversed(modes[1:])], con.width)[0])


def _dB_cell(value, at_edge: bool) -> str:
    """A peak reduction (dB) for the table, ``*`` at a band edge; ``-`` where there is none (a peak of
    zero: no response to compare)."""
    import math

    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    text = f"{value:.1f}"  # 0.1 dB is what a peak reduction is read to (every digit in the CSV)
    return ("0.0" if text == "-0.0" else text) + ("*" if at_edge else "")
