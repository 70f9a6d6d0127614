"""``flexdamp calibrate``: fit the lost constants to Table 1 and explain where it contradicts itself."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from ._app import InputError, ScenarioOpt, _console, app
from ..outputs import atomic_path, check_out_dir, check_out_file, write_text

DEFAULT_CAL_OUT = Path("flexdamp-calibrate")


#: The most extra starts ``--starts`` takes: each is a least-squares fit of its own, and more than a few
#: dozen add nothing to a fit of two or three constants that ``--profile`` would not show.
MAX_STARTS = 64


@app.command()
def calibrate(
    param: Optional[list[str]] = typer.Option(None, "--param", "-p",
                                              help="Constant to fit (repeatable): rho, R_a, V_max, d, h, m_i, r_i, "
                                                   "J_phi, J_l. Default rho and R_a."),
    scenario: Optional[Path] = ScenarioOpt,
    out: Path = typer.Option(DEFAULT_CAL_OUT, "--out", "-o", help="Output folder (a folder of its own: the "
                             "record, its CSVs and the fitted scenario)."),
    j_full: bool = typer.Option(False, "--j-full", help="Read Table 1's J without the 1/2 of Eq. 5.1."),
    jp: str = typer.Option("J_P_abs", "--jp", help="Read Table 1's J_P as J_P_abs (absolute) or J_P_net (its "
                           "magnitude), the names place --jp takes (here 'abs' and 'net' are accepted too)."),
    jd: str = typer.Option("total", "--jd", help="Read J_D over 'total' or 'beam' energy."),
    starts: int = typer.Option(3, "--starts", help="Extra starts of the search (Latin hypercube), at most 64."),
    downweight: float = typer.Option(0.1, "--downweight", help="Weight of the cells no fit reproduces, in the refit."),
    no_readings: bool = typer.Option(False, "--no-readings", help="Skip refitting under the other readings."),
    no_confirm: bool = typer.Option(False, "--no-confirm", help="Skip the saturated runs (Lyapunov only)."),
    write_scenario: Optional[Path] = typer.Option(None, "--write-scenario",
                                                  help="Also write the fitted constants as a scenario TOML."),
    profile: int = typer.Option(0, "--profile", help="Points per fitted constant of its profile (others refitted "
                                "across its range; profile.csv, profile.png); 0: none."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress lines."),
) -> None:
    """Fit lost constants to Table 1 (Lyapunov search, saturated confirmation); readings, consistency, bounds."""
    from ..study.calibrate import DEFAULT_PARAMS, PARAMS, Reading, fitted_scenario_toml
    from ..study.calib_columns import calibration_columns
    from ..study.cases import write_columns
    from ..study.calibration_run import run_calibration
    from ..study.results import dumps

    params = tuple(dict.fromkeys(param or DEFAULT_PARAMS))
    bad = [p for p in params if p not in PARAMS]
    if bad:
        raise InputError(f"param: unknown constant {bad[0]!r}; choose from {', '.join(PARAMS)}")
    reading_jp = {"J_P_abs": "abs", "J_P_net": "net", "abs": "abs", "net": "net"}.get(jp)
    if reading_jp is None:
        raise InputError(f"jp: must be J_P_abs or J_P_net (got {jp!r})")
    if jd not in ("total", "beam"):
        raise InputError(f"jd: must be 'total' or 'beam' (got {jd!r})")
    if not 0 <= starts <= MAX_STARTS:  # each start is a least-squares fit of its own
        raise InputError(f"starts: must be an integer in [0, {MAX_STARTS}] (got {starts})")
    if profile != 0 and not 2 <= profile <= 50:
        raise InputError(f"profile: must be 0 (none) or 2-50 points (got {profile})")
    if not 0 <= downweight <= 1:
        raise InputError(f"downweight: must be in [0, 1] (got {downweight})")
    if scenario is not None:
        from ..scenario import load_scenario

        load_scenario(scenario)  # bad input before any run
    check_out_dir(out)  # outputs checked before the fit (minutes), not after
    if write_scenario is not None:
        check_out_file(write_scenario, "write-scenario")
    con = _console()
    from .progress import on_terminal

    step = (lambda s: None) if quiet or not on_terminal() else (lambda s: con.print(f"{s}...", style="dim"))
    rec, tables, main = run_calibration(params, Reading(not j_full, reading_jp, jd), scenario=scenario, n_starts=starts,
                                        downweight=downweight, readings=not no_readings, confirm=not no_confirm,
                                        profile=profile, on_step=step)
    rec["provenance"] = provenance(params, scenario, j_full, jp, jd, starts, downweight, no_readings, no_confirm,
                                   profile)
    write_text(out / "calibration.json", dumps(rec))
    for name, t in tables.items():
        with atomic_path(out / name) as tmp:
            t.to_csv(tmp, index=False, float_format="%.10g", lineterminator="\n")
        write_columns(out / name, calibration_columns(name, t.columns))
    if "profile.csv" in tables:
        from ..study.calib_profile import profile_figure

        profile_figure(out / "profile.png", tables["profile.csv"], main.defaults)
    toml = fitted_scenario_toml(main)
    write_text(out / "study-fitted.toml", toml)
    if write_scenario is not None:
        write_text(write_scenario, toml, "write-scenario")
    print_summary(con, rec)
    also = f" (the fitted scenario also as {write_scenario})" if write_scenario is not None else ""
    con.print(f"wrote calibration.json, study-fitted.toml and {len(tables)} CSV files, each with its "
              f"<name>_columns.csv (units), into {out}{also}")


def command_line(params, scenario, j_full: bool, jp: str, jd: str, starts: int, downweight: float,
                 no_readings: bool, no_confirm: bool, profile: int = 0) -> list[str]:
    """The canonical ``flexdamp calibrate`` arguments of a run (every option that changes the record;
    not ``--out``, ``--write-scenario`` or ``--quiet``), as a list for re-running it."""
    args = ["calibrate"]
    for p in params:
        args += ["-p", p]
    if scenario is not None:
        args += ["--scenario", str(scenario)]
    if j_full:
        args.append("--j-full")
    args += ["--jp", jp, "--jd", jd, "--starts", str(starts), "--downweight", f"{downweight:g}"]
    if no_readings:
        args.append("--no-readings")
    if no_confirm:
        args.append("--no-confirm")
    if profile:
        args += ["--profile", str(profile)]
    return args


def provenance(*options) -> dict:
    """Which command wrote a record, with which flexdamp, when (UTC)."""
    import datetime
    import shlex

    from .. import __version__

    args = command_line(*options)
    return {"command": "flexdamp " + shlex.join(args), "args": args, "flexdamp_version": __version__,
            "created": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")}


def print_summary(con, rec: dict) -> None:
    """Terminal summary (tables fit in 100 columns)."""
    from rich.table import Table

    from ..study.calibration_record import reading_row_label
    from ..study.tables import SHORT, kind_legend

    m = rec["main"]
    fom = m["figure_of_merit"]
    t = Table(title=f"Consistent with Table 1 ({m['reading']['label']})", width=100)
    for c in ("constant", "fitted", "default", "range", "identified"):
        t.add_column(c)
    for n, f in m["fitted"].items():
        idn = m["identifiability"].get("params", {}).get(n, {})
        t.add_row(n, f"{f['value']:.4g} {f['unit']}", f"{f['default']:.4g}", f"{f['range'][0]:g}-{f['range'][1]:g}",
                  f"{idn.get('identified', '-')} ({idn.get('spread', '-')})" + (" at bound" if idn.get("at_bound") else ""))
    con.print(t)
    if m["identifiability"].get("degenerate"):
        con.print("the fit is degenerate: constants are not separately identified", style="yellow")
    kinds = ("proof_mass", "reaction_wheel", "planar_truss", "planar_truss_proof_mass")
    t = Table(title="RMS of log10(ours / Table 1)", width=100, caption=kind_legend(kinds))
    for c in ("", "overall", *(SHORT[k] for k in kinds)):  # the short names every terminal table uses
        t.add_column(c, justify="right")

    def row(label: str, f: dict | None) -> None:
        if f:
            a = f["per_actuator"]
            t.add_row(label, *(f"{v:.3f}" for v in (f["overall"], a.get("proof_mass"), a.get("reaction_wheel"),
                                                    a.get("planar_truss"), a.get("planar_truss_proof_mass"))))
    row("default (Lyapunov)", fom["default"])
    row("fitted (Lyapunov)", fom["fitted"])
    sat = fom.get("fitted_saturated") or {}
    row("default (saturated)", sat.get("default"))
    row("fitted (saturated)", sat.get("fitted"))
    dw = rec.get("downweighted")
    if dw:
        row("down-weighted refit", dw["figure_of_merit"]["fitted"])
        row("  ... weighted", dw["figure_of_merit"]["fitted_weighted"])
    con.print(t)
    rows = []
    for r in rec["reading_switches"]:
        v = r.get("fom_unsaturated")
        if v is None or v != v:  # NaN in the saturated rows
            v = r.get("fom_saturated")
        if v is not None and v == v:  # a row of runs made (--no-readings, --no-confirm: none)
            rows.append((reading_row_label(r), f"{v:.3f}"))
    if rows:
        t = Table(title="Reading switches (refit per reading; J_P on saturated runs)", width=100)
        t.add_column("reading", max_width=70)
        t.add_column("RMS", justify="right")
        for row_ in rows:
            t.add_row(*row_)
        con.print(t)
    if rec["unreproducible"]:
        t = Table(title="Cells no fitted set brings within a factor 2", width=100)
        for c in ("cell", "best", "reason"):
            t.add_column(c, max_width=70 if c == "reason" else None)
        for u in rec["unreproducible"]:
            t.add_row(f"{u['actuator']} {u['initial']} {u['index']}", f"x{u['best_factor']:.2g}", u["reason"])
        con.print(t)
