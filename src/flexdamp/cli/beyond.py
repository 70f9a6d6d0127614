"""``flexdamp place``, ``sweep``, ``export``: the study's Sec. 7 extensions."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Optional

import typer

from ._app import (DEFAULT_OUT, InputError, JobsOpt, ScenarioOpt, _console, _full_state, _jobs, _nodes, _note,
                   _scenario, app)
from ..outputs import atomic_path, check_out_dir, check_out_file, write_text
from .progress import on_terminal, progress_bars, simulated_seconds

_INDICES = ("J_D", "J_P", "J_P_abs", "J_P_net", "J", "J_R")


def _weights(text: Optional[str]) -> Optional[dict[str, float]]:
    if text is None:
        return None
    out: dict[str, float] = {}
    for part in text.split(","):
        name, sep, val = part.partition("=")
        name = name.strip()
        if not sep or name not in _INDICES:
            raise InputError(f"weights: expected INDEX=WEIGHT pairs with INDEX in {', '.join(_INDICES)}, "
                             f"e.g. J_D=1,J_R=10 (got {part.strip()!r})")
        try:
            w = float(val)
        except ValueError:
            w = math.nan
        if not (math.isfinite(w) and w >= 0):
            raise InputError(f"weights: {name}: must be a finite number >= 0 (got {val.strip()!r})")
        if name in out:
            raise InputError(f"weights: {name} is given twice")
        out[name] = w
    if not any(out.values()):
        raise InputError(f"weights: at least one weight must be > 0 (got {text!r})")
    return out


@app.command()
def place(
    actuator: str = typer.Option("proof_mass", "--actuator", "-a", help="Actuator type to place."),
    count: Optional[int] = typer.Option(None, "--count", "-k",
                                        help="Units to place (default the study's: 3; 1 for the trusses)."),
    elements: Optional[int] = typer.Option(None, "--elements", "-e", help="Beam elements (default the scenario's)."),
    rank_by: Optional[str] = typer.Option(None, "--rank-by", "-r",
                                          help="J_D (default), J_P, J_P_abs, J_P_net, J or J_R (minimised); "
                                          "J_P is --jp's variant."),
    jp: str = typer.Option("J_P_abs", "--jp", help="What J_P means: J_P_abs (the variant beside Table 1 in the "
                           "study report; one stepped run per placement: 3-6 s each on a 20-element beam, minutes "
                           "where the voltages ring its highest modes) or J_P_net (exact, no stepping)."),
    verify: int = typer.Option(0, "--verify", help="Re-run the top K placements with the voltage limit "
                               "(time-stepped, the scenario's [simulation]) and print both rankings."),
    weights: Optional[str] = typer.Option(None, "--weights", "-w", help="Minimise a weighted sum, e.g. J_D=1,J_R=10."),
    initial: str = typer.Option("all", "--initial", "-i", help="Initial condition: all, mode1, 1,3, ..."),
    jobs: Optional[int] = JobsOpt,
    nodes: Optional[str] = typer.Option(None, "--nodes", "-n", help="Candidate nodes (default every valid one)."),
    scenario: Optional[Path] = ScenarioOpt,
    out: Path = typer.Option(DEFAULT_OUT, "--out", "-o", help="Directory for placement.csv/.parquet, placement_columns.csv (units), placement.json and pareto.png."),
    controller: str = typer.Option("lqr", "--controller", "-c", help="lqr (the study's) or energy_lqr."),
    exhaustive_limit: int = typer.Option(5000, "--exhaustive-limit", help="Largest exhaustive search."),
    top: int = typer.Option(10, "--top", help="Placements to print."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
) -> None:
    """Rank actuator placements by an index (exhaustive when affordable, greedy + local moves otherwise)."""
    from ..explore.placement import ActuatorFactory, PlacementProblem, pareto_front, place as run_place

    if rank_by is not None and rank_by not in _INDICES:
        raise InputError(f"rank-by: must be one of {', '.join(_INDICES)} (got {rank_by!r})")
    if rank_by is not None and weights is not None:
        raise InputError("weights: give --weights or --rank-by, not both (the weighted sum is the ranking)")
    rank_by = rank_by or "J_D"
    if jp not in ("J_P_abs", "J_P_net"):
        raise InputError(f"jp: must be J_P_abs or J_P_net (got {jp!r})")
    if verify < 0:
        raise InputError(f"verify: must be >= 0 (got {verify})")
    if top < 1:
        raise InputError(f"top: must be an integer >= 1 (got {top})")
    if exhaustive_limit < 1:
        raise InputError(f"exhaustive-limit: must be an integer >= 1 (got {exhaustive_limit})")
    _full_state(controller)
    workers = _jobs(jobs)
    w = _weights(weights)
    overrides: dict = {"study": {"cases": []}}
    if elements is not None:
        from ..scenario.params import MAX_ELEMENTS

        if not 1 <= elements <= MAX_ELEMENTS:
            raise InputError(f"elements: must be an integer in [1, {MAX_ELEMENTS}] (got {elements}; the limit keeps "
                             f"memory and run time bounded: a {MAX_ELEMENTS}-element beam has {4 * MAX_ELEMENTS} "
                             "states, and a placement search assembles one plant per candidate)")
        overrides["beam"] = {"n_elements": elements}
    from ..actuators import actuator_class
    from ..plant import check_placement
    from ..scenario import ScenarioBuilder, load_scenario

    sc = load_scenario(scenario, overrides)
    build = ScenarioBuilder(sc)
    beam, boundary = build.beam(), build.boundary
    n = beam.n_elements
    cls = actuator_class(actuator)  # where units may sit and the study's placement are the class's
    count = count if count is not None else cls.study_units
    given = _nodes(nodes)
    if given is not None and len(set(given)) < len(given):
        raise InputError(f"nodes: each candidate node once (got {nodes})")
    cand = given or cls.candidate_nodes(n, boundary)
    energy = sc.initial_energy(initial)
    c = sc.control
    factory = ActuatorFactory(actuator, build.motor(), tuple(sorted(sc.actuator_values(actuator).items())))
    for k in sorted(set(cand)):  # every candidate must fit the beam on its own (before counting them)
        try:
            check_placement(beam, [factory(k)], boundary)
        except ValueError as exc:
            raise InputError(f"nodes: node {k}: {str(exc).split(': ', 1)[-1]}") from None
    if len(set(cand)) < count:
        raise InputError(f"count: {count} units need at least {count} candidate nodes (have {len(set(cand))})")
    problem = PlacementProblem(beam, factory, count, tuple(cand), initial=initial, Q=c.Q.value, R=c.R.value,
                               boundary=boundary, controller=controller, energy_weight=c.energy_weight.value,
                               stroke_weight=c.stroke_weight.value, energy=energy)
    check_out_dir(out)
    t0 = time.perf_counter()
    with progress_bars(quiet) as bars:
        table, method = run_place(problem, rank_by=rank_by, weights=w, workers=workers,
                                  exhaustive_limit=exhaustive_limit, progress=bars.task("place"), jp=jp)
        wall = time.perf_counter() - t0
        if verify:
            checked = _verify(problem, table, verify, sc.simulation_kwargs(), _rank_key(rank_by, w, jp),
                              bars.task("verify"))
    study = cls.study_nodes(n) if count == cls.study_units else None
    study_row = None
    if study is not None:
        hit = table[table["nodes"] == study]
        study_row = hit.iloc[0].to_dict() if len(hit) else problem.evaluate(study)
    jp_col = "J_P_abs" if "J_P_abs" in table else "J_P_net"
    files = _write_place(table, out, study, pareto_front(table, jp_col, "J_D"), actuator, n)  # before printing
    try:  # the same E0 on every placement: each mode holds its prescribed strain energy
        e0 = problem.start_energy(table.iloc[0]["nodes"])
    except (ValueError, ArithmeticError):  # (LinAlgError is a ValueError)
        e0 = None
    start = {"initial": initial, "E0": None if e0 is None else float(f"{e0:.10g}"), "elements": n,
             "V_max": float(build.motor().V_max)}
    files.append(_write_place_meta(out, table, method, checked if verify else None, start))
    ranked = list(_rank_key(rank_by, w, jp))  # never left out of the terminal's table
    _print_place(table, method, study, study_row, ranked, top, actuator, n, controller, wall, workers, start)
    if verify:
        _print_verify(checked, table.attrs["ranked_by"])
    _console().print("wrote " + ", ".join(str(f) for f in files))


def _rank_key(rank_by: str, w: dict[str, float] | None, jp: str) -> dict[str, float]:
    """The table columns a placement is scored on, with their weights (one column, weight 1, without ``w``)."""
    from ..explore.placement import rank_column

    return {rank_column(a, jp): b for a, b in w.items()} if w else {rank_column(rank_by, jp): 1.0}


def _verify(problem, table, k, sim_kwargs, key: dict[str, float], progress):
    """The top ``k`` placements re-run WITH the voltage limit, scored on the same ``key`` (column: weight)."""
    import pandas as pd

    from ..study.parallel import Ticker

    rows = []
    top = table[table["error"] == ""].head(k)
    tick = Ticker(progress, len(top))
    for _, r in top.iterrows():
        try:
            row = problem.saturated(r["nodes"], **sim_kwargs)
        except (ValueError, ArithmeticError) as exc:
            row = {"nodes": r["nodes"], "error": f"{type(exc).__name__}: {exc}"}
        row["rank_unsaturated"] = int(r["rank"])
        row["score_unsaturated"] = float(r["score"])
        rows.append(row)
        tick(f"nodes {','.join(map(str, r['nodes']))}")
    df = pd.DataFrame(rows)
    df["score_saturated"] = [sum(b * row.get(a, math.nan) for a, b in key.items()) if not row.get("error") else math.inf
                             for row in rows]
    df = df.sort_values(["score_saturated", "rank_unsaturated"], kind="stable").reset_index(drop=True)
    df.insert(0, "rank_saturated", range(1, len(df) + 1))
    return df


def _print_verify(df, ranked_by) -> None:
    from rich.table import Table

    t = Table(title=f"Top {len(df)} re-run with the voltage limit (time-stepped)",
              caption=f"both ranked by {ranked_by.split(',')[0]}: the unsaturated loop vs runs with the voltage limit")
    cols = ["rank_unsaturated", "rank_saturated", "nodes", "score_unsaturated", "score_saturated", "saturated_time"]
    heads = ["rank unsat.", "rank sat.", "nodes", "score unsat.", "score sat.", "saturated (s)"]
    for c, h in zip(cols, heads):
        t.add_column(h, justify="left" if c == "nodes" else "right")
    for _, r in df.sort_values("rank_unsaturated").iterrows():
        t.add_row(*[",".join(map(str, r["nodes"])) if c == "nodes" else _fmt(r.get(c, "")) for c in cols])
    _console().print(t)


def _write_place_meta(out: Path, table, method, checked, start: dict) -> Path:
    import json

    meta = {"ranked_by": table.attrs["ranked_by"], "method": method, **start,
            "mesh": f"Q I weighs this {start['elements']}-element model's nodal states: J and the gain depend on "
                    "the mesh, so the indices compare with the study's only on its 4 elements",
            "indices": "J, J_P_net, J_D, J_R exact to t = inf for the unsaturated loop (Lyapunov); J_P_abs, "
                       "when present, from one time-stepped unsaturated run per placement"}
    if checked is not None:
        rows = checked.assign(nodes=[",".join(map(str, t)) for t in checked["nodes"]])
        meta["verify"] = json.loads(rows.to_json(orient="records"))
    return write_text(out / "placement.json", json.dumps(meta, indent=1))


def _fmt(v) -> str:
    """A cell as compare's and simulate's tables write numbers (:func:`flexdamp.study.tables.fmt`)."""
    from ..study.tables import fmt

    return fmt(v, 4) if isinstance(v, float) else str(v)


def _over_limit(table, v_max: float) -> str:
    """How many placements command more than ``v_max`` at t = 0: their indices need more than the motors give."""
    if "V_command_0" not in table or not math.isfinite(v_max):
        return ""
    over = int((table["V_command_0"] > v_max).sum())
    return (f"; {over} of {len(table)} command more than V_max = {v_max:g} V at t = 0 (V_command_0 in the CSV): "
            "they saturate, and their indices with the limit differ from these (--verify K re-runs the top K "
            "with it)") if over else ""


def _print_place(table, method, study, study_row, ranked, top, actuator, n, controller, wall, workers,
                 start: dict) -> None:
    from rich.table import Table

    from ..study.tables import narrowest_fit

    from ..explore.placement import workers_used

    e0 = "" if start["E0"] is None else f", E0 = {start['E0']:.4g} J"
    # the processes the search ran on (an exhaustive one: all at once; the heuristic's batches: up to -j)
    used = workers_used(len(table), workers) if method.startswith("exhaustive") else f"up to {workers}"
    failed = (table.head(top)["error"] != "").any() or bool(study_row and study_row.get("error"))
    every = ["rank", "nodes", "J", "J_P_net"] + (["J_P_abs"] if "J_P_abs" in table else []) + \
        ["J_D", "J_R", "zeta_1", "zeta_min"] + (["error"] if failed else [])

    def build(left: tuple[str, ...]) -> Table:
        cols = [c for c in every if c not in left]
        energies = ", ".join(c for c in ("J_P_net", "J_P_abs", "J_R") if c in cols)  # the units of those shown
        units = "; ".join(u for u in (f"{energies} in J" if energies else "", "J_D in J s" if "J_D" in cols else "")
                          if u)
        gone = f"; left out at this width: {', '.join(left)} (every column is in placement.csv)" if left else ""
        t = Table(title=f"{actuator} placements on a {n}-element beam ({controller}; from {start['initial']}{e0})",
                  caption=f"ranked by {table.attrs['ranked_by']}; {units}; "
                          f"{method}; {len(table)} evaluated in {wall:.1f} s "
                          f"with {used} worker(s)" + _over_limit(table, start["V_max"]) + gone)
        for col in cols:  # the error text folds: the table stays within the terminal
            t.add_column(col, justify="right" if col not in ("nodes", "error") else "left",
                         overflow="fold" if col == "error" else "ellipsis", no_wrap=col != "error",
                         max_width=30 if col == "error" else None)
        for _, r in table.head(top).iterrows():
            t.add_row(*[",".join(map(str, r["nodes"])) if c == "nodes" else _fmt(r.get(c, "")) for c in cols])
        if study_row is not None:
            rank = table.index[table["nodes"] == tuple(study)]
            t.add_row(*[("study " if c == "rank" else "") +
                        (",".join(map(str, study)) if c == "nodes" else
                         (str(int(table.loc[rank[0], 'rank'])) if len(rank) else "-") if c == "rank" else
                         _fmt(study_row.get(c, ""))) for c in cols], style="bold cyan")
        return t

    optional = [(c,) for c in ("zeta_min", "J_R", "zeta_1", "J_P_net") if c not in ranked]
    t, _ = narrowest_fit(build, optional, _console().width)
    _console().print(t)
    bad = int((table["error"] != "").sum())
    if bad:
        _console().print(f"{bad} placement(s) failed (see the error column: e.g. no LQR design to the Riccati "
                         "residual tolerance); ranked last")


def _write_place(table, out: Path, study, front, actuator, n) -> list[Path]:
    from ..explore.placement import placement_columns

    df = table.copy()
    df["nodes"] = [",".join(map(str, t)) for t in df["nodes"]]
    df["pareto"] = table.index.isin(front.index)
    files = [out / "placement.csv", out / "placement_columns.csv"]
    with atomic_path(files[0]) as tmp:
        df.to_csv(tmp, index=False)
    with atomic_path(files[1]) as tmp:  # the units and meanings a CSV header cannot carry
        placement_columns(df.columns).to_csv(tmp, index=False)
    try:
        import pyarrow  # noqa: F401

        with atomic_path(out / "placement.parquet") as tmp:
            df.to_parquet(tmp, index=False)
        files.append(out / "placement.parquet")
    except ImportError:
        _note("pyarrow is not installed: placement.parquet not written (pip install 'flexdamp[parquet]')")
    files.append(plot_pareto(out / "pareto.png", table, front, study, f"{actuator}, {n} elements"))
    return files


def plot_pareto(path: Path, table, front, study, title: str) -> Path:
    """Damping (J_D) against electrical energy (J_P) of every placement; the front and the study's marked."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ok = table[table["error"] == ""]
    jp = "J_P_abs" if "J_P_abs" in table else "J_P_net"
    fig, ax = plt.subplots(figsize=(7, 5))
    ax.scatter(ok[jp], ok["J_D"], s=10, c="0.6", label=f"placements ({len(ok)})")
    f = front.sort_values(jp)
    ax.plot(f[jp], f["J_D"], "-o", color="C3", ms=4, label=f"Pareto front ({len(f)})")
    if study is not None:
        hit = ok[ok["nodes"] == tuple(study)]
        if len(hit):
            ax.scatter(hit[jp], hit["J_D"], marker="*", s=220, color="C0", zorder=5,
                       label=f"study placement {','.join(map(str, study))}")
    best = ok.iloc[0] if len(ok) else None
    if best is not None:
        ax.annotate(",".join(map(str, best["nodes"])), (best[jp], best["J_D"]), fontsize=8)
    if len(ok) and ok[jp].min() > 0 and ok[jp].max() / ok[jp].min() > 100:
        ax.set_xscale("log")
    ax.set_xlabel("J_P_abs, absolute electrical energy (J)" if jp == "J_P_abs" else "J_P_net, net electrical energy (J)")
    ax.set_ylabel("J_D, integral of system energy (J s)")
    ax.set_title(f"Placement: damping vs energy ({title})")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    try:
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=120)
    finally:
        plt.close(fig)
    return path


@app.command()
def sweep(
    spec: Path = typer.Argument(..., help="Sweep spec TOML (base scenario, [grid] and/or [[cases]])."),
    out: Optional[Path] = typer.Option(None, "--out", "-o", help="Directory (default flexdamp-out/sweep-<spec name>)."),
    jobs: Optional[int] = JobsOpt,
    scheduler: Optional[str] = typer.Option(
        None, "--scheduler", help="Dask distributed scheduler address, e.g. tcp://host:8786. Use only a scheduler "
        "you trust: Dask's protocol deserialises pickles, so the scheduler can run code in this process."),
    resume: bool = typer.Option(True, "--resume/--no-resume", help="Keep finished cases (default) or start over."),
    retry_failed: bool = typer.Option(False, "--retry-failed", help="Rerun cases recorded with an error."),
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar."),
) -> None:
    """Run a grid/list of scenario variations; incremental, resumable tidy results (CSV, Parquet)."""
    from ..explore.pool import check_scheduler
    from ..explore.sweep import load_spec, run_sweep

    workers = _jobs(jobs)
    check_scheduler(scheduler)
    s = load_spec(spec)  # validates every case before anything runs
    out = out if out is not None else DEFAULT_OUT / f"sweep-{spec.stem}"
    check_out_dir(out)
    where = f"Dask at {scheduler}" if scheduler else f"{workers} local process(es)"
    if on_terminal():  # off a terminal only results are printed
        _console().print(f"sweep {s.name!r}: {len(s.cases)} case(s) on {where} -> {out}")
    with progress_bars(quiet) as bars:
        res = run_sweep(s, out, workers=workers, scheduler=scheduler, resume=resume, retry_failed=retry_failed,
                        progress=bars.task("sweep"))
    _console().print(f"ran {len(res.ran)} case(s) in {res.wall:.1f} s, {len(res.skipped)} already done, "
                     f"{len(res.failed)} failed; {len(res.table)} of {len(s.cases)} in the table")
    if res.failed:
        errs = res.table.set_index("case_id").loc[res.failed, "error"]
        by_id = {c.case_id: c for c in s.cases}
        for cid, e in list(errs.items())[:5]:  # by its parameters, as the progress names it (the id: results.csv)
            _console().print(f"  {s.describe(by_id[cid]) if cid in by_id else cid} ({cid}): {e}")
    for note in res.notes:
        _console().print(note)
    if res.parquet_note:
        _note(res.parquet_note)
    _console().print("wrote " + ", ".join(str(f) for f in res.files))
    bad = int((res.table["error"].fillna("").astype(str) != "").sum()) if "error" in res.table else 0
    if bad:  # earlier runs' failures kept by a resume count too: the table is not whole
        import sys

        print(f"error: {bad} of {len(s.cases)} sweep case(s) failed at run time (results.csv's error column; "
              f"--retry-failed reruns them); the {len(res.table) - bad} other finished case(s) are kept",
              file=sys.stderr)
        raise typer.Exit(1)


@app.command()
def export(
    actuator: str = typer.Option(..., "--actuator", "-a", help="Actuator type, e.g. proof_mass."),
    nodes: Optional[str] = typer.Option(None, "--nodes", "-n", help="Beam nodes (default the study's)."),
    fmt: Optional[str] = typer.Option(None, "--format", "-f", help="mat, npz, json or m (default from --out's suffix)."),
    out: Path = typer.Option(..., "--out", "-o", help="File to write."),
    controller: Optional[str] = typer.Option(None, "--controller", "-c", help="lqr or energy_lqr (the gain; default the scenario's control.controller: lqr)."),
    initial: Optional[str] = typer.Option(None, "--initial", "-i",
                                          help="m: the initial condition the script simulates (default the study's first); "
                                          "mat, npz, json: added to the study's initial states written."),
    t_final: Optional[float] = typer.Option(None, "--t-final", "--t-max",
                                            help="m: seconds to integrate (default: as long as flexdamp's run, to "
                                            "simulation.energy_tol of E0; --t-max as in simulate and rates)."),
    scenario: Optional[Path] = ScenarioOpt,
    quiet: bool = typer.Option(False, "--quiet", "-q", help="No progress bar (the m script's reference run)."),
) -> None:
    """Write M, C, K, F, A, B, the gain, Q, R, V_max, motor constants, output rows and the study's
    initial states (MATLAB/Octave .mat, NumPy, JSON), or an Octave/MATLAB script (m) that rebuilds
    the saturated loop, simulates one initial condition with ode15s and prints J, J_P and J_D."""
    import numpy as np

    from ..plant import export_plant, modal_initial_state
    from ..plant.export import EXPORT_FORMATS
    from ..simulate.api import indices_out_dt
    from ..study.cases import prepare, run_case

    if out.is_dir():  # before the format, which a folder's name would otherwise stand in for
        ends = [f".{e}" for e in EXPORT_FORMATS]
        raise InputError(f"out: {out} is a folder; give a file name ending {', '.join(ends[:-1])} or {ends[-1]}")
    f = (fmt or out.suffix.lstrip(".")).lower()
    if f not in EXPORT_FORMATS:
        raise InputError(f"format: must be one of {', '.join(EXPORT_FORMATS)} (got {f or out.name!r})")
    if out.suffix.lstrip(".").lower() != f:
        raise InputError(f"out: the file name must end in .{f} for --format {f} (got {out.name!r})")
    _full_state(controller)
    if t_final is not None and not (math.isfinite(t_final) and t_final > 0):
        raise InputError(f"t-final: must be a finite number of seconds > 0 (got {t_final!r})")
    if t_final is not None and f != "m":
        raise InputError(f"t-final: only the m script simulates (got --format {f}; the data formats hold no run)")
    sc = _scenario(scenario)
    kinds_nodes = _nodes(nodes)
    check_out_file(out)
    plant, design = prepare(sc, actuator, kinds_nodes, controller=controller)
    initials = list(sc.study.initials)
    if initial is not None and initial not in initials:
        initials.append(initial)
    states = {i: modal_initial_state(plant, i, energy=sc.initial_energy(i)) for i in initials}
    c = sc.control  # J is the study's index whatever the controller minimised
    Q, R = plant.state_weight(c.Q.value), c.R.value * np.eye(plant.n_motors)
    extra: dict = {}
    if f == "m":
        from ..plant.octave import SHADOWED_NAMES

        if out.stem in SHADOWED_NAMES:
            _note(f"warning: out: {out.name} shadows Octave's function {out.stem} (a warning at every run, or a "
                  "broken script if the script calls it); a name such as minimast_pm.m avoids it")
        ini = initial or initials[0]
        with progress_bars(quiet) as bars:  # the reference run, which the script's J, J_P and J_D are set against
            bar = bars.task("reference run")
            seconds = simulated_seconds(bar)
            span = t_final or sc.simulation.t_max.value  # its indices alone are read: no time series kept
            run = run_case(sc, actuator, kinds_nodes, ini, prepared=(plant, design), controller=controller,
                           t_max=t_final, progress=seconds, out_dt=indices_out_dt(span, sc.simulation.out_dt.value))
        extra = dict(initial=ini, t_final=t_final or run.result.t_end, reference=run.result.indices.as_dict())
    with atomic_path(out) as tmp:
        export_plant(plant, tmp, f, design=design, Q=Q, R=R, initial_states=states, **extra)
    path = out
    note = " (free-floating: the zero-momentum coordinates, see deflate_rigid_body)" if plant.boundary == "free" else ""
    what = (f"; simulates {extra['initial']} to {extra['t_final']:.4g} s (Octave's ode15s needs about 0.5-2 s of "
            "wall time per simulated second; J, J_P_net and J_D get the exact remainder, J_P_abs each motor's net "
            "one, a lower bound a longer --t-final sharpens)"
            if extra else f"; initial states {', '.join(states)}")
    law = controller or sc.control.controller.value
    weights = "" if law == "lqr" else f"; Q and R are the study's J weights, not the weights {law} designed the gain with"
    _console().print(f"wrote {path}: {plant.n_q} coordinates, {plant.n_states} states, {plant.n_motors} motors, "
                     f"gain of {law}{what}{note}{weights}")
