"""The ``flexdamp`` command line: ``modes``, ``simulate``, ``compare``, ``params``.

Bad input of any kind ends with ONE line ``error: <field>: <message>`` on stderr
and exit status 2, never a traceback; results computed before the error are
still written.
"""

from __future__ import annotations

import math
import os
import re
import sys
from pathlib import Path
from typing import Any, Optional

import typer
from rich.console import Console

try:  # newer typer vendors click and raises its own copies of click's exceptions
    from typer._click import exceptions as clickexc
except ImportError:  # pragma: no cover - older typer depends on click
    from click import exceptions as clickexc
__all__ = ["app", "main"]

app = typer.Typer(
    add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
    help="Compare actuators for vibration control of a flexible beam (Clark's planar comparison).",
)

DEFAULT_OUT = Path("flexdamp-out")
_FIELD = re.compile(r"^[\w.\[\]\-]+( [\w.\-/]+)?: ")


class InputError(ValueError):
    """Bad command-line input: ``field: message``."""


def _console() -> Console:
    # rich defaults to 80 columns off a terminal, which folds the wide comparison table
    return Console(width=None if sys.stdout.isatty() else 200)


def _nodes(text: Optional[str]) -> Optional[list[int]]:
    if text is None:
        return None
    try:
        nodes = [int(p) for p in text.split(",") if p.strip()]
    except ValueError:
        raise InputError(f"nodes: expected comma-separated integers such as 2,3,4 (got {text!r})") from None
    return nodes or None


def _vmax(text: Optional[str]) -> Optional[float]:
    if text is None:
        return None
    if text.strip().lower() in ("none", "inf"):
        return math.inf
    try:
        v = float(text)
    except ValueError:
        v = float("nan")
    if not v > 0:
        raise InputError(f"vmax: must be a number > 0 V or 'none' (got {text!r})")
    return v


def _positive(name: str, value: Optional[float], unit: str) -> Optional[float]:
    if value is not None and not (value > 0 and math.isfinite(value)):
        raise InputError(f"{name}: must be a finite number > 0 {unit} (got {value})")
    return value


def _scenario(path: Optional[Path]):
    from .study import load_scenario

    return load_scenario(path)


ScenarioOpt = typer.Option(None, "--scenario", "-s", help="Scenario TOML overriding the default (any subset).")


@app.command()
def modes(
    scenario: Optional[Path] = ScenarioOpt,
    actuator: Optional[str] = typer.Option(None, "--actuator", "-a", help="Actuator type; default every study case."),
    nodes: Optional[str] = typer.Option(None, "--nodes", "-n", help="Beam nodes, e.g. 2,3,4."),
    out: Path = typer.Option(DEFAULT_OUT, "--out", "-o", help="Directory for the mode-shape PNGs."),
    n_plot: int = typer.Option(4, "--plot-modes", help="Modes per plot."),
) -> None:
    """Natural frequencies (Hz) of the bare beam and with actuators (locked, free); mode-shape PNGs."""
    from .plant import assemble
    from .study.tables import flexible, frequency_table

    sc = _scenario(scenario)
    beam = sc.beam()
    bare = assemble(beam, [])
    if actuator is not None:
        cases = [(actuator, _nodes(nodes) if nodes else None)]
    else:
        if nodes is not None:
            raise InputError("nodes: give --actuator with --nodes")
        cases = [(c.actuator, c.nodes) for c in sc.cases()]
    plants = []
    for kind, nd in cases:
        plants.append((kind, nd, assemble(beam, sc.actuators(kind, nd))))
    columns: dict[str, list[float]] = {"bare beam": list(bare.locked_modes().frequencies_hz)}
    notes = []
    for kind, nd, plant in plants:
        label = kind + (f"@{','.join(map(str, nd))}" if nd else "")
        columns[f"{label} locked"] = list(plant.locked_modes().frequencies_hz)
        free, n_rigid = flexible(plant.modes().frequencies_hz)
        columns[f"{label} free"] = free
        if n_rigid:
            notes.append(f"{label}: {n_rigid} rigid-body (0 Hz) free mode(s) not shown")
    _console().print(frequency_table(columns, f"Natural frequencies (Hz), {beam.n_elements}-element beam",
                                     "; ".join(notes)))
    from .study import plots

    written = [plots.plot_mode_shapes(out / "modes_bare.png", bare, None, n_plot, "Mode shapes: bare beam")]
    for kind, nd, plant in plants:
        written.append(plots.plot_mode_shapes(out / f"modes_{kind}.png", bare, plant, n_plot,
                                              f"Mode shapes: {kind}"))
    _console().print("wrote " + ", ".join(str(p) for p in written))


@app.command()
def simulate(
    actuator: str = typer.Option(..., "--actuator", "-a", help="Actuator type, e.g. proof_mass."),
    nodes: Optional[str] = typer.Option(None, "--nodes", "-n", help="Beam nodes, e.g. 2,3,4 (default the study's)."),
    initial: str = typer.Option("mode1", "--initial", "-i", help="mode1, mode2, mode3, all, or a list like 1,3."),
    scenario: Optional[Path] = ScenarioOpt,
    integrator: Optional[str] = typer.Option(None, "--integrator", help="exact, rk2 or radau."),
    dt: Optional[float] = typer.Option(None, "--dt", help="Base / RK2 step (s)."),
    vmax: Optional[str] = typer.Option(None, "--vmax", help="Voltage limit (V) or 'none'."),
    t_end: Optional[float] = typer.Option(None, "--t-end", help="Time limit of the run (s)."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Write the time series CSV and PNG plots here."),
) -> None:
    """One closed-loop run: J, J_P (net, drawn, absolute), J_D, saturation, energy audit."""
    from .simulate import INTEGRATORS
    from .study import run_case
    from .study.tables import run_table

    sc = _scenario(scenario)
    if integrator is not None and integrator not in INTEGRATORS:
        raise InputError(f"integrator: must be one of {', '.join(INTEGRATORS)} (got {integrator!r})")
    node_list = _nodes(nodes)
    res = run_case(sc, actuator, node_list, initial, integrator=integrator, dt=_positive("dt", dt, "s"),
                   V_max=_vmax(vmax), t_max=_positive("t-end", t_end, "s"))
    where = f" at nodes {','.join(map(str, node_list))}" if node_list else ""
    _console().print(run_table(res.row, f"{actuator}{where}, initial {initial}"))
    if out is not None:
        _write_run(out, res)


def _write_run(out: Path, res) -> None:
    from .study import plots

    out.mkdir(parents=True, exist_ok=True)
    csv = out / "timeseries.csv"
    res.result.to_dataframe(res.plant).to_csv(csv, index=False)
    import pandas as pd

    pd.DataFrame([res.row]).to_csv(out / "summary.csv", index=False)
    name = f"{res.kind}, {res.initial}"
    files = [csv, out / "summary.csv",
             plots.plot_energy(out / "energy.png", res.result, f"System energy: {name}"),
             plots.plot_tip(out / "tip.png", res.plant, res.result, f"Beam tip deflection: {name}"),
             plots.plot_voltage(out / "voltage.png", res.plant, res.result, f"Motor voltages: {name}"),
             plots.plot_actuator_coordinates(out / "actuator_coordinates.png", res.plant, res.result,
                                             f"Actuator coordinates: {name}")]
    _console().print("wrote " + ", ".join(str(p) for p in files))


@app.command()
def compare(
    scenario: Optional[Path] = ScenarioOpt,
    out: Path = typer.Option(DEFAULT_OUT, "--out", "-o", help="Directory for compare.csv."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
    actuator: Optional[list[str]] = typer.Option(None, "--actuator", "-a", help="Only this type (repeatable)."),
    initial: Optional[list[str]] = typer.Option(None, "--initial", "-i", help="Only this initial condition (repeatable)."),
) -> None:
    """Every actuator system x initial condition, beside the study's Table 1; writes compare.csv."""
    from .study.cases import compare as run_compare
    from .study.cases import results_frame
    from .study.tables import compare_table

    sc = _scenario(scenario)
    out.mkdir(parents=True, exist_ok=True)
    csv = out / "compare.csv"
    rows: list[dict[str, Any]] = []

    def save(row: dict[str, Any]) -> None:
        # rewrite after every case so an error or Ctrl-C later keeps what was computed
        rows.append(row)
        results_frame(rows).to_csv(csv, index=False)

    if initial:
        for spec in initial:
            sc.initial_energy(spec)  # validates the spec before any run
    df = run_compare(sc, kinds=actuator or None, initials=initial or None, progress=not quiet, on_row=save)
    df.to_csv(csv, index=False)
    _console().print(compare_table(df))
    _console().print(f"wrote {csv} ({len(df)} rows, {df['wall_time'].sum():.1f} s of simulation)")


@app.command()
def params(scenario: Optional[Path] = ScenarioOpt,
           out: Optional[Path] = typer.Option(None, "--out", "-o", help="Also write provenance.csv here.")) -> None:
    """Every parameter of the scenario with its unit and provenance (study, derived, assumed, user)."""
    from rich.table import Table

    df = _scenario(scenario).provenance()
    t = Table(title="Scenario parameters and provenance")
    for c in df.columns:
        t.add_column(c)
    for _, r in df.iterrows():
        t.add_row(*[str(v) for v in r])
    _console().print(t)
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
        df.to_csv(out / "provenance.csv", index=False)


def _one_line(field: str, message: str) -> str:
    message = " ".join(str(message).split())
    return f"error: {field}: {message}" if field else f"error: {message}"


def _describe(exc: BaseException) -> str:
    msg = " ".join(str(exc).split()) or type(exc).__name__
    if _FIELD.match(msg):
        return _one_line("", msg)
    return _one_line("input", msg)


def _usage(exc: clickexc.UsageError) -> str:
    param = getattr(exc, "param", None)
    hint = None
    if param is not None:
        opts = getattr(param, "opts", None) or [param.name]
        hint = opts[0].lstrip("-")
    elif isinstance(exc, clickexc.NoSuchOption):
        hint = exc.option_name.lstrip("-")
        return _one_line(hint, "no such option" + (f"; did you mean {', '.join(exc.possibilities)}?"
                                                   if exc.possibilities else ""))
    if isinstance(exc, clickexc.MissingParameter):
        return _one_line(hint or "usage", "missing (required)")
    msg = exc.message if isinstance(exc, clickexc.BadParameter) else exc.format_message()
    m = re.match(r"No such command '(.*)'", msg)
    if m:
        return _one_line("command", f"no such command {m.group(1)!r}; see flexdamp --help")
    return _one_line(hint or "usage", msg)


def main(argv: list[str] | None = None) -> int:
    """Run the CLI; returns the exit status (0, 2 for bad input, 1 for an internal error)."""
    command = typer.main.get_command(app)
    try:
        rc = command.main(args=argv, prog_name="flexdamp", standalone_mode=False)
        return rc if isinstance(rc, int) else 0
    except clickexc.UsageError as exc:
        if type(exc).__name__ == "NoArgsIsHelpError" and exc.ctx is not None:
            print(exc.ctx.get_help())  # bare `flexdamp` (or a bare group): the help, status 2 as click does
            return 2
        print(_usage(exc), file=sys.stderr)
        return 2
    except (typer.Abort, KeyboardInterrupt):
        print("error: interrupted", file=sys.stderr)
        return 130
    except (ValueError, ArithmeticError, KeyError, OSError) as exc:
        print(_describe(exc), file=sys.stderr)
        return 2
    except Exception as exc:  # a bug, not bad input: still one line unless asked for the traceback
        if os.environ.get("FLEXDAMP_DEBUG"):
            raise
        print(_one_line("internal", f"{type(exc).__name__}: {exc} (set FLEXDAMP_DEBUG=1 for the traceback)"),
              file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
