"""``flexdamp study``: the whole comparison in one command (Table 1, figures, findings, report, results.json)."""

from __future__ import annotations

import json
import re
import time
from pathlib import Path
from typing import Optional

import typer

from ._app import InputError, JobsOpt, ScenarioOpt, _console, _dt_named, _full_state, _jobs, _method_options, _scenario, app
from ..outputs import check_out_dir
from .progress import progress_bars

DEFAULT_STUDY_OUT = Path("flexdamp-study")


def _controllers(text: str) -> list[str]:
    from ..control import CONTROLLERS

    # the study reads the gain K itself: the full-state controllers only, and one message for any other name
    names = [c.strip() for c in text.split(",") if c.strip()]
    if not names:
        full = [k for k, c in CONTROLLERS.items() if c.full_state]
        raise InputError(f"controllers: give at least one of {', '.join(full)}")
    return list(dict.fromkeys(_full_state(c, "controllers") for c in names))


def _read_old(path: Optional[Path]) -> Optional[dict]:
    if path is None:
        return None
    if Path(path).is_dir():  # an earlier study's output folder: its results.json
        path = Path(path) / "results.json"
    try:
        old = json.loads(Path(path).read_text(encoding="utf-8"))
        if not isinstance(old, dict) or "table" not in old or "findings" not in old:
            raise InputError(f"compare-to: {path}: not a results.json of flexdamp study (a JSON "
                             f"{type(old).__name__} without its tables)")
        return old
    except FileNotFoundError:
        raise InputError(f"compare-to: {path}: no such file") from None
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"compare-to: {path}: not a readable results.json ({exc.__class__.__name__})") from None


@app.command()
def study(
    scenario: Optional[Path] = ScenarioOpt,
    out: Path = typer.Option(DEFAULT_STUDY_OUT, "--out", "-o", help="Output folder (a folder of its own: a study "
                             "removes the files of its earlier run there that its report no longer mentions)."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress display (for scripts)."),
    integrator: Optional[str] = typer.Option(None, "--integrator", help="exact (default), rk2 or radau; "
                                             "a non-exact run is also compared with exact."),
    dt: Optional[float] = typer.Option(None, "--dt", help="Step (s): the exact engine's switch-detection step "
                                       "(default adaptive) or RK2's fixed step (required)."),
    compare_to: Optional[Path] = typer.Option(None, "--compare-to", help="An older results.json (or the folder of an earlier study): print what changed."),
    rtol: float = typer.Option(1e-6, "--rtol", help="Relative tolerance of --compare-to."),
    no_sensitivity: bool = typer.Option(False, "--no-sensitivity", help="Skip the sensitivity runs."),
    controllers: str = typer.Option("lqr,energy_lqr", "--controllers", help="Comma-separated: lqr, energy_lqr."),
    no_figures: bool = typer.Option(False, "--no-figures", help="Skip the PNG figures (tables, JSON and report only)."),
    calibration: Optional[Path] = typer.Option(None, "--calibration", help="A calibration.json (flexdamp calibrate) for "
                                               "the section 'Why our numbers differ from Table 1' (default: the "
                                               "shipped record, on the default scenario; 'none': no section)."),
    jobs: Optional[int] = JobsOpt,
    realism: bool = typer.Option(False, "--realism", help="Add the section on 1 % damping, a current limit, "
                                 "proof-mass end stops, a slew rate and the motor inductance (mode 1; Radau runs: "
                                 "tens of minutes)."),
    practical: bool = typer.Option(False, "--practical", help="Add the second table: the four actuators under LQR, "
                                   "LQG, DVF/IFF and digital LQR on an 8-element truth model with 1 % damping and "
                                   "the current limit, and the robustness to unmodelled modes (mode 1; Radau runs: "
                                   "about 3 min on a loaded 2-core machine)."),
    dimensions: Optional[int] = typer.Option(None, "--dimensions", help="2: the planar study; 3: the study in three "
                                             "dimensions (spatial.md, spatial.json; default the scenario's "
                                             "structure.dimensions)."),
    animate: bool = typer.Option(False, "--animate", help="With --dimensions 3: also a GIF of each case's "
                                 "controlled response (one more run and 1-5 min of drawing per case on this machine)."),
) -> None:
    """Reproduce the study: Table 1 beside the study's, Figures 2 and 10-15, findings, sensitivity, report."""
    from ..study.report import remove_stale, write_outputs
    from ..study.parallel import run_groups
    from ..study.results import plan_study
    from ..study.sensitivity import plan_sensitivity

    start = time.perf_counter()
    # every input is checked before any case runs
    sc = _scenario(scenario, integrator, dt)
    if sc.disturbance.active:
        raise InputError("disturbance: the study runs free decays from its initial conditions; the scenario's "
                         "[disturbance] is read by flexdamp simulate (set its kind = \"none\" for the study)")
    if dimensions is not None and dimensions not in (2, 3):
        raise InputError(f"dimensions: must be 2 (the planar study) or 3 (got {dimensions})")
    if (dimensions or sc.structure.dimensions.value) == 3:
        if realism:
            raise InputError("realism: the realism section is of the planar study (drop --realism or --dimensions 3)")
        if practical:
            raise InputError("practical: the second table is of the planar study (drop --practical or --dimensions 3)")
        _spatial(sc, out, quiet, _jobs(jobs), animate)
        return
    if animate:
        raise InputError("animate: the animations are of the 3-D study (add --dimensions 3)")
    ctrls = _controllers(controllers)
    method, options = _method_options(sc, integrator, dt)
    if not rtol > 0:
        raise InputError(f"rtol: must be > 0 (got {rtol})")
    old = _read_old(compare_to)
    if sc.hardware.active and not no_sensitivity:
        raise InputError("hardware: the sensitivity runs use the exact engine, which does not model the scenario's "
                         "[hardware]; add --no-sensitivity")
    from ..study.calibration_record import read_calibration, shipped_calibration

    cal = None
    if calibration is None:
        cal = shipped_calibration() if scenario is None else None  # the shipped record fits the default scenario
    elif str(calibration).lower() != "none":
        try:
            cal = read_calibration(Path(calibration).read_text(encoding="utf-8"), str(calibration))
        except FileNotFoundError:
            raise InputError(f"calibration: {calibration}: no such file") from None
        except (OSError, UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError) as exc:
            raise InputError(f"calibration: {calibration}: not a calibration.json ({exc.__class__.__name__})") from None
    jobs = _jobs(jobs)
    check_out_dir(out)
    with progress_bars(quiet) as bars:
        with _dt_named(sc, integrator):
            plan = plan_study(sc, ctrls, on_case=bars.task("cases"), method=method, options=options)
            groups = [plan.group]
            if not no_sensitivity:  # its runs share the cases' pool: they fill the processes the last cases leave idle
                splan = plan_sensitivity(scenario, sc, controller=plan.primary, on_run=bars.task("sensitivity"))
                groups.append(splan.group)
            got = run_groups(groups, jobs)
            if isinstance(got[0], BaseException):
                raise got[0]
        run = plan.finish(got[0])
        sens = None
        if not no_sensitivity:
            if isinstance(got[1], BaseException):  # Ctrl-C or a failure in the sensitivity runs: keep the cases
                write_outputs(out, run, None, run_time=time.perf_counter() - start, figures=False, calibration=cal)
                raise got[1]
            sens = splan.finish(got[1], run.reference if run.reference is not None else run.table)
        table = None
        if realism:
            from ..study.realism import realism_table

            table = realism_table(sc, progress=bars.task("realism"))
        prac = prac_table = None
        if practical:
            prac, prac_table = _practical(sc, jobs, bars.task("second table"))
        files = write_outputs(out, run, sens, run_time=time.perf_counter() - start, figures=not no_figures,
                              calibration=cal, jobs=jobs, realism=table, practical=prac, practical_table=prac_table,
                              progress=bars.task("report"))
    removed, listed = remove_stale(out, files)
    con = _console()
    _summary(con, out)  # a result: -q takes away the progress display only, as on every command
    con.print(f"wrote {len(files)} files into {out} (report: {files['report.html']})")
    if removed:
        con.print(f"removed {len(removed)} file(s) of the earlier run that this report does not mention: "
                  + ", ".join(removed))
    if listed:
        con.print(f"left {len(listed)} file(s) in {out} that this run did not write (not flexdamp's list, "
                  "so not removed): " + ", ".join(listed))
    if old is not None:
        _print_changes(con, old, json.loads(files["results.json"].read_text(encoding="utf-8")), rtol, compare_to)


def _practical(sc, jobs: int, progress):
    """``--practical``: the second table (:mod:`flexdamp.study.practical`) and the spillover section."""
    from ..scenario.params import ScenarioError
    from ..study.practical import practical_results, practical_table, spillover_section

    n = sc.beam_params.n_elements.value
    truth = 2 * n  # twice the design's elements (TRUTH_ELEMENTS = 8 on the study's 4)
    spill = 10 * n  # the spillover section's finer truth (40 on the study's 4)
    try:
        table = practical_table(sc, truth, jobs=jobs, progress=progress)
        return practical_results(table, sc, truth, spillover_section(sc, spill), spill), table
    except ScenarioError as exc:
        raise InputError(f"practical: {exc}") from None


def _spatial(sc, out: Path, quiet: bool, jobs: Optional[int], animate: bool = False) -> None:
    """The 3-D study (:mod:`flexdamp.study.spatial`) into ``out``."""
    from ..study.spatial import run_spatial_study, write_spatial_outputs

    check_out_dir(out)
    with progress_bars(quiet) as bars:
        study = run_spatial_study(sc, progress=bars.task("3-D runs"), jobs=jobs)
    files = write_spatial_outputs(out, study, scenario=sc, animate=animate)
    con = _console()
    for f in study.findings:
        con.print(f"{f['claim']}: {f['result']}")
    con.print(f"wrote {len(files)} files into {out} (3-D study: {files['spatial.md']}; {study.wall_time:.0f} s)")


def _summary(con, out: Path) -> None:
    from rich.table import Table

    res = json.loads((out / "results.json").read_text(encoding="utf-8"))
    from ..study.findings import jp_label
    from ..study.report import short_name, verdict_cells
    from ..study.tables import compact_to_fit

    beside = res["jp_column_beside_table1"]
    t = Table(title="Findings of Sec. 7.1", caption=f"ours: energy judged on {jp_label(res['findings_jp'])}; "
              f"beside it on {beside}, the variant beside Table 1, and on J_P_drawn, the energy drawn from the "
              "supply (as the report's verdicts, where each claim is in full)")
    t.add_column("finding", no_wrap=True)  # a short name (at most 24 characters)
    t.add_column("ours")
    for c in (f"ours on {beside}", "ours on J_P_drawn", "study's Table 1"):  # holds, fails, (J_D only)
        t.add_column(c, max_width=10)
    t.add_column("agree?")
    for f in res["findings"]:  # the claims in the study's words: the report
        t.add_row(short_name(f["id"]), *verdict_cells(f, beside))
    con.print(compact_to_fit(t, con.width))


#: results.json fields that are not results: timing and the host's software, never compared
_NOT_RESULTS = re.compile(r"(^software(\.|$)|(^|\.)(wall_time|run_time|seconds|host|hostname|created)(\.|\[|$))")
_SHOWN_CHANGES = 20
#: Round-off diagnostics (zero in exact arithmetic, ~1e-11 in practice): changed only beyond an absolute
#: DIAGNOSTIC_ATOL, as another BLAS, thread count or numba moves them by their own size
_DIAGNOSTICS = re.compile(r"(^|\.)(energy_audit|riccati_residual)[a-z_]*(\.|\[|$)")
DIAGNOSTIC_ATOL = 1e-8


def _real_change(where: str, a, b) -> bool:
    num = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (a, b))
    return not (num and _DIAGNOSTICS.search(where) and abs(b - a) <= DIAGNOSTIC_ATOL)


#: The width of the changes table's old and new columns, and the longest value a cell shows as it is (two
#: lines of it; longer: cut by :func:`_short`).
_VALUE_WIDTH = 24
_LONGEST_CELL = 2 * _VALUE_WIDTH


def _short(value) -> str:
    """A value for one cell of the changes table: a dict or list by its size, a long text cut."""
    if isinstance(value, dict):
        return f"(a dict of {len(value)} key{'s' if len(value) != 1 else ''})"
    if isinstance(value, list):
        return f"(a list of {len(value)} item{'s' if len(value) != 1 else ''})"
    text = str(value)
    return text if len(text) <= _LONGEST_CELL else text[:_LONGEST_CELL - 3] + "..."


def _texts_apart(a: str, b: str) -> tuple[str, str]:
    """Two long texts cut to where they differ (the common start left out as "..."), so the changes table
    shows the change, not two equal beginnings."""
    if len(a) <= _LONGEST_CELL and len(b) <= _LONGEST_CELL:
        return a, b
    start = next((i for i, (x, y) in enumerate(zip(a, b)) if x != y), min(len(a), len(b)))
    start = max(0, start - 12)  # a little context before the change
    return tuple(_short(("..." if start else "") + t[start:]) for t in (a, b))


def _only_in(a, b) -> str | None:
    """``"old"`` or ``"new"`` when a change is a section (a dict or list) in one of the two results only
    (:func:`~flexdamp.study.results.diff_results` marks a missing key's section ``(present)``/``(removed)`` or
    ``(absent)``/``(added)``; a section switched off is ``null``)."""
    if (a, b) == ("(present)", "(removed)") or (isinstance(a, (dict, list)) and b is None):
        return "old"
    if (a, b) == ("(absent)", "(added)") or (a is None and isinstance(b, (dict, list))):
        return "new"
    return None


def _print_changes(con, old: dict, new: dict, rtol: float, path: Path) -> None:
    from rich.table import Table

    from ..study.results import diff_results

    changes = [c for c in diff_results(old, new, rtol=rtol) if not _NOT_RESULTS.search(c[0]) and _real_change(*c)]
    # a section in one results only (e.g. --no-sensitivity against a run with it): one line each, not its contents
    sections = [(w, _only_in(a, b), a if _only_in(a, b) == "old" else b) for w, a, b in changes
                if _only_in(a, b) is not None]
    changes = [c for c in changes if _only_in(c[1], c[2]) is None]
    tol = f"{rtol:g}".replace("e-0", "e-").replace("e+0", "e+")

    def rel(a, b) -> float | None:
        num = all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in (a, b))
        return (abs(b - a) / max(abs(a), abs(b))) if num and (a or b) else None

    numbers = sorted(((w, a, b, rel(a, b)) for w, a, b in changes if rel(a, b) is not None),
                     key=lambda c: -c[3])
    others = [(w, a, b, None) for w, a, b in changes if rel(a, b) is None]
    for where, side, value in sections[:_SHOWN_CHANGES]:
        size = f" {_short(value)}" if isinstance(value, (dict, list)) else ""
        con.print(f"{where}: only in the {side} results{size}")
    if len(sections) > _SHOWN_CHANGES:
        con.print(f"... and {len(sections) - _SHOWN_CHANGES} more section(s) in one of the two results only")
    if not changes:
        con.print(f"no change beyond rtol {tol} against {path}" + (" in what both hold" if sections else "") +
                  f" (timing and software fields ignored; the round-off diagnostics energy_audit and "
                  f"riccati_residual to {DIAGNOSTIC_ATOL:g} absolute)")
        return
    line = f"{len(numbers)} number(s) differ beyond rtol {tol}"
    if numbers:
        line += f"; largest {numbers[0][3]:.3g} (relative) at {numbers[0][0]}"
    if others:
        line += f"; {len(others)} other value(s) changed"
    con.print(line)  # one line: the values are in the table, what was ignored in its caption
    # the scenario's own changes first (the inputs: what explains the rest), then the results' numbers,
    # largest change first, then the texts that changed with them
    ordered = numbers + others
    shown = ([c for c in ordered if c[0].startswith("scenario.")]
             + [c for c in ordered if not c[0].startswith("scenario.")])[:_SHOWN_CHANGES]
    t = Table(title=f"Changed against {path} (rtol {tol})" + (
        f": the first {len(shown)} of {len(changes)}" if len(shown) < len(changes) else ""),
        caption=f"timing and software fields ignored; energy_audit and riccati_residual compared to "
                f"{DIAGNOSTIC_ATOL:g} absolute; a long text cut to where it changed")
    for c in ("where", "old", "new", "rel. change"):  # the values fold narrower than the path to them
        t.add_column(c, justify="left" if c == "where" else "right", overflow="fold",
                     max_width=None if c == "where" else _VALUE_WIDTH if c != "rel. change" else 11)
    for where, a, b, r in shown:
        old_cell, new_cell = _texts_apart(a, b) if isinstance(a, str) and isinstance(b, str) else (_short(a), _short(b))
        t.add_row(where, old_cell, new_cell, "" if r is None else f"{r:.3g}")
    con.print(t)
