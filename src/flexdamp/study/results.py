"""The study run: every case simulated once, its numbers as a deterministic table and JSON.

:func:`run_study` simulates each (actuator system, controller, initial condition)
exactly once for its indices (to the energy tolerance, recording only what the run needs),
and the few runs a figure draws once more for their time series only (``t_record`` = the
longest figure span, sampled finely enough for the modes that carry energy). The same
index runs feed Table 1, the findings and ``results.json``.

Determinism: numbers are rounded to :data:`SIG` significant digits, keys are sorted,
and no wall time or date goes into the CSV or the JSON (the report states run time).
"""

from __future__ import annotations

import dataclasses
import json
import math
from functools import partial
from dataclasses import dataclass, field
from typing import Any, Callable, Iterable

import numpy as np
import pandas as pd

from ..metrics import modal_damping, rigid_labels
from .cases import (RESULT_COLUMNS, TABLE1_COLUMNS, CaseResult, _sim_kwargs, case_nodes, expected_cost, prepare,
                    run_case)
from .parallel import JobGroup, Ticker
from .realism import AS_BUILT_INITIALS, DAMPING, as_built_table, damped_scenario
from .reference import TABLE1_JP_COLUMN, table1
from ..scenario import DT_OPTION, Scenario
from ..simulate import make_options

__all__ = ["StudyRun", "StudyPlan", "run_study", "plan_study", "case_rows", "to_jsonable", "dumps", "diff_results", "SIG",
           "FIGURE_SPAN", "TABLE_COLUMNS", "SERIES_DT", "FIGURE_PLOTS"]

#: Significant digits kept in the CSV and JSON.
SIG = 10
#: Longest time span of a figure (s): Figs. 11-14 cover 20 s.
FIGURE_SPAN = 20.0
#: Output interval (s) of the time series drawn in figures. The all-mode start excites modes up to
#: 234 Hz (the planar truss's eighth), 4.3 samples a period at 1 ms; the curves drawn (E, the tip
#: deflection, the truss coordinates) are low-pass: their lines between 1 ms samples stay within 1 %
#: of the peak of a 0.1 ms sampling (tests/study/test_figures.py). The velocities would not; the
#: default 10 ms of the index runs would alias even those curves (no index depends on either).
SERIES_DT = 1e-3
#: Initial conditions whose time series a figure draws (Figs. 11-15: the all-mode runs).
FIGURE_PLOTS = ("all",)
#: Columns of the regenerated Table 1 (per case), before the per-mode damping columns: the
#: one schema of every results table (:data:`~flexdamp.study.cases.RESULT_COLUMNS`) and Table 1's.
TABLE_COLUMNS = RESULT_COLUMNS + TABLE1_COLUMNS


def rnd(v: Any, sig: int = SIG) -> Any:
    """``v`` rounded to ``sig`` significant digits (floats only; NaN/inf become None)."""
    if isinstance(v, (bool, np.bool_)):
        return bool(v)
    if isinstance(v, (int, np.integer)):
        return int(v)
    if isinstance(v, (float, np.floating)):
        v = float(v)
        if not math.isfinite(v):
            return None
        return float(f"{v:.{sig}g}")
    return v


def to_jsonable(obj: Any) -> Any:
    """Nested dicts/lists/frames with every float rounded; NaN -> None."""
    if isinstance(obj, pd.DataFrame):
        return [to_jsonable(r) for r in obj.to_dict(orient="records")]
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [to_jsonable(v) for v in obj.tolist()]
    if obj is None or (isinstance(obj, float) and math.isnan(obj)):
        return None
    return rnd(obj)


def dumps(obj: Any) -> str:
    """Deterministic JSON text (sorted keys, rounded floats, trailing newline)."""
    return json.dumps(to_jsonable(obj), indent=1, sort_keys=True, allow_nan=False) + "\n"


@dataclass
class StudyRun:
    """All runs of a study and what was derived from them.

    Attributes
    ----------
    scenario : Scenario
    runs : dict
        ``(actuator, controller, initial) -> CaseResult`` (with time series up to ``t_record``).
    damping : dict
        ``(actuator, controller) -> DataFrame`` of :func:`flexdamp.metrics.modal_damping`.
    table : DataFrame
        One row per run: :data:`TABLE_COLUMNS` plus ``zeta_1..zeta_n`` (closed-loop damping ratios).
    sim : dict
        The simulation settings used, in the scenario's names (integrator, dt, ...).
    reference : DataFrame or None
        The same table from the exact integrator when ``sim`` used another one.
    series : dict
        ``(actuator, controller, initial) -> SimulationResult`` of the runs the figures draw,
        recorded every :data:`SERIES_DT` over ``t_record`` (series only: their indices are
        the index runs' in ``runs``).
    as_built : DataFrame or None
        :func:`~flexdamp.study.realism.as_built_table`: the primary controller's mode-1 cells
        with 1 % structural damping (exact engine) beside the idealised runs; ``None`` when
        not asked for, empty when skipped (``as_built_skipped`` says why).
    """

    scenario: Scenario
    runs: dict[tuple[str, str, str], CaseResult]
    damping: dict[tuple[str, str], pd.DataFrame]
    table: pd.DataFrame
    sim: dict[str, Any]
    reference: pd.DataFrame | None = None
    wall_time: float = 0.0
    extras: dict[str, Any] = field(default_factory=dict)
    series: dict[tuple[str, str, str], Any] = field(default_factory=dict)
    as_built: pd.DataFrame | None = None
    as_built_skipped: str | None = None

    def series_of(self, key: tuple[str, str, str]):
        """The recorded time series (a ``SimulationResult``) of run ``key`` for a figure, or ``None``."""
        return self.series.get(key)

    def open_loop_zero_eigenvalues(self) -> dict[str, int]:
        """Per actuator, how many eigenvalues of the open loop (``V = 0``, the motors shorted) are zero
        (``|lambda| <= 1e-9 max(|lambda|max, 1)``): positions that nothing but the loop holds."""
        out: dict[str, int] = {}
        for (kind, _, _), case in self.runs.items():
            if kind not in out:
                ev = np.abs(np.linalg.eigvals(case.plant.A))
                out[kind] = int(np.sum(ev <= 1e-9 * max(float(ev.max()), 1.0)))
        return out

    @property
    def primary(self) -> str:
        """The controller the figures and findings use: ``lqr`` (the study's) when it was run."""
        ctrls = [c for _, c, _ in self.runs]
        return "lqr" if "lqr" in ctrls else ctrls[0]


def case_rows(runs: dict[tuple[str, str, str], CaseResult],
              damping: dict[tuple[str, str], pd.DataFrame]) -> pd.DataFrame:
    """The regenerated Table 1: one row per run, Table 1's values and ratios beside (LQR rows only)."""
    ref = table1().set_index(["actuator", "initial"])
    rows = []
    for (kind, ctrl, initial), res in runs.items():
        r = res.row
        out = {k: r.get(k) for k in TABLE_COLUMNS if k in r}
        out["nodes"] = r["nodes"] or "-"
        have = ctrl == "lqr" and (kind, initial) in ref.index
        for ours, col in (("J", "J"), (TABLE1_JP_COLUMN, "J_P"), ("J_D", "J_D")):
            t1 = float(ref.loc[(kind, initial), col]) if have else None
            out[f"{col}_table1"] = t1
            out[f"{ours}_ratio"] = (r[ours] / t1) if (have and r[ours] is not None and t1) else None
        d = damping[(kind, ctrl)]
        # the modes whose zeta_k is a rigid motion's (the label resembles the mode's shape but does not bend it)
        out["rigid_labels"] = ",".join(map(str, rigid_labels(d)))
        for m, z in zip(d["mode"], d["zeta_closed"]):
            out[f"zeta_{int(m)}"] = float(z)
        rows.append(out)
    df = pd.DataFrame(rows)
    zcols = sorted([c for c in df.columns if c.startswith("zeta_")], key=lambda c: int(c.split("_")[1]))
    return df[[c for c in TABLE_COLUMNS if c in df.columns] + ["rigid_labels"] + zcols]


@dataclass
class StudyPlan:
    """A study's runs before they run (:func:`plan_study`): its jobs, to run alone or beside
    others' (:func:`.parallel.run_groups`), and ``finish(results)``, the :class:`StudyRun`."""

    group: JobGroup
    primary: str
    finish: Callable[[list[Any]], StudyRun]


def run_study(
    scenario: Scenario,
    controllers: Iterable[str] = ("lqr", "energy_lqr"),
    *,
    t_record: float = FIGURE_SPAN,
    on_case: Callable[[str, int, int], None] | None = None,
    jobs: int = 1,
    as_built: bool = True,
    **sim_overrides: Any,
) -> StudyRun:
    """Simulate every study case once per controller and initial condition.

    Parameters
    ----------
    scenario : Scenario
    controllers : iterable of str
        ``"lqr"`` (the study's) and/or ``"energy_lqr"`` (Sec. 7.2).
    t_record : float
        Span (s) of the time series of the runs a figure draws (the primary controller's
        all-mode runs, :data:`FIGURE_PLOTS`), recorded every :data:`SERIES_DT` by a second,
        series-only run; the index runs record nothing they need not, and stop at the
        energy tolerance whatever the figures span (so no index depends on it).
    on_case : callable, optional
        ``on_case(description, done, total)`` after each run (progress display).
    jobs : int
        Local processes for the independent runs (:func:`~flexdamp.study.parallel.run_jobs`).
    **sim_overrides
        ``method, options, ...`` of :func:`flexdamp.simulate.simulate` replacing the
        scenario's ``[simulation]`` (as in :func:`~flexdamp.study.run_case`); when the
        method is not ``"exact"``, every case is also run with the exact method (its
        default options, indices only) and the table is stored in ``reference``.
    as_built : bool
        Also run the primary controller's :data:`~flexdamp.study.realism.AS_BUILT_INITIALS`
        cells on the plant with 1 % modal damping (exact engine: a few short runs) for the
        report's as-built section (:attr:`StudyRun.as_built`); skipped when the scenario's beam
        is already damped or the run models ``[hardware]``.
    """
    plan = plan_study(scenario, controllers, t_record=t_record, on_case=on_case, as_built=as_built, **sim_overrides)
    return plan.finish(plan.group.run(jobs))


def plan_study(
    scenario: Scenario,
    controllers: Iterable[str] = ("lqr", "energy_lqr"),
    *,
    t_record: float = FIGURE_SPAN,
    on_case: Callable[[str, int, int], None] | None = None,
    as_built: bool = True,
    **sim_overrides: Any,
) -> StudyPlan:
    """The runs of :func:`run_study` (its parameters but ``jobs``), every plant and design built
    and checked: a bad case fails here, before any simulation runs."""
    controllers = list(dict.fromkeys(controllers))
    cases = scenario.cases()
    initials = list(scenario.study.initials)
    settings = _sim_kwargs(scenario, sim_overrides)
    options = make_options(settings["method"], settings["options"])  # bad options fail before any run
    # a [hardware] run has no exact counterpart: the exact engine does not model the hardware
    other = settings["method"] != "exact" and settings.get("hardware") is None
    primary = "lqr" if "lqr" in controllers else controllers[0]
    # build every plant and design first: a bad case fails before any simulation runs
    prepared = {}
    for i, case in enumerate(cases):
        for ctrl in controllers:
            prepared[(case.actuator, ctrl)] = (case, prepare(scenario, case.actuator, case.nodes,
                                                             where=f"study.cases[{i}].nodes", controller=ctrl))
    if other:
        # a one-step run of each plant checks the fixed step (e.g. RK2 stability) before the real runs
        step = getattr(options, "step", None)
        probe = {**sim_overrides, "t_max": 2 * step if step else 1e-3, "power_split": False}
        for (kind, ctrl), (case, prep) in prepared.items():
            run_case(scenario, kind, case.nodes, initials[0], prepared=prep, controller=ctrl, **probe)
    exact_kw = {k: v for k, v in sim_overrides.items() if k not in ("method", "options")}
    damped, skipped = None, None
    if as_built:
        damped = damped_scenario(scenario) if settings.get("hardware") is None else None
        if damped is None:
            skipped = "the scenario is not the idealised case (its beam is damped or it models [hardware])"
        elif not set(AS_BUILT_INITIALS) & set(initials):
            damped, skipped = None, f"no {' or '.join(AS_BUILT_INITIALS)} run in study.initials to compare with"
    damped_prep = {}
    if damped is not None:
        for i, case in enumerate(cases):
            damped_prep[case.actuator] = prepare(damped, case.actuator, case.nodes, where=f"study.cases[{i}].nodes",
                                                 controller=primary)
    series_kw = {**sim_overrides, "t_max": min(t_record, settings["t_max"]), "t_record": t_record,
                 "power_split": False, "out_dt": min(SERIES_DT, settings["out_dt"])}
    tasks: list[tuple[str, tuple[str, str, str], str, dict[str, Any]]] = []
    for (kind, ctrl), (case, prep) in prepared.items():
        for initial in initials:
            key = (kind, ctrl, initial)
            tasks.append(("run", key, f"{kind} {ctrl} {initial}", sim_overrides))
            if other:
                tasks.append(("ref", key, f"{kind} {ctrl} {initial} (exact, for comparison)",
                              {**exact_kw, "method": "exact"}))
            if t_record > 0 and ctrl == primary and initial in FIGURE_PLOTS:
                tasks.append(("series", key, f"{kind} {ctrl} {initial} (time series for the figures)", series_kw))
    # the damped cells run as the idealised exact ones do (the runs', or the reference runs' settings)
    damped_kw = {**exact_kw, "method": "exact"} if other else sim_overrides
    for kind in damped_prep:
        for initial in (i for i in initials if i in AS_BUILT_INITIALS):
            tasks.append(("damped", (kind, primary, initial), f"{kind} {primary} {initial} ({DAMPING:.0%} damping)",
                          damped_kw))
    for kind, ctrl in prepared:  # the damping labels: in the workers too (a second each, serial, was idle time)
        tasks.append(("damping", (kind, ctrl, ""), f"{kind} {ctrl} (closed-loop damping)", {}))

    def job(what: str, kind: str, ctrl: str, initial: str, kw: dict[str, Any]) -> Callable[[], Any]:
        case, prep = prepared[(kind, ctrl)]
        sc = scenario
        if what == "damping":
            return partial(modal_damping, prep[0], prep[1].K)
        if what == "damped":
            sc, prep = damped, damped_prep[kind]

        def go() -> tuple:
            res = run_case(sc, kind, case_nodes(case, prep[0]), initial, prepared=prep, controller=ctrl, **kw)
            return res.row, res.result, res.x0
        return go

    tick = Ticker(on_case, len(tasks))

    def done(i: int, _: Any) -> None:
        tick(tasks[i][2])

    def finish(out: list[Any]) -> StudyRun:
        runs: dict[tuple[str, str, str], CaseResult] = {}
        ref_runs: dict[tuple[str, str, str], CaseResult] = {}
        series: dict[tuple[str, str, str], Any] = {}
        damping: dict[tuple[str, str], pd.DataFrame] = {}
        damped_rows = []
        for (what, key, _, _), got in zip(tasks, out):
            if what == "damping":
                damping[key[:2]] = got
                continue
            row, result, x0 = got
            if what == "series":
                series[key] = result
            elif what == "damped":
                damped_rows.append(row)
            else:
                case, (plant, design) = prepared[key[:2]]
                (runs if what == "run" else ref_runs)[key] = CaseResult(key[0], case.nodes, key[2], plant, design,
                                                                       x0, result, row)
        built = None
        if as_built:
            ideal = ref_runs if other else runs
            built = as_built_table([r.row for r in ideal.values()], damped_rows)
        return StudyRun(scenario, runs, damping, case_rows(runs, damping), _settings_record(settings, t_record),
                        case_rows(ref_runs, damping) if other else None, series=series, as_built=built,
                        as_built_skipped=skipped)

    group = JobGroup([job(what, *key, kw) for what, key, _, kw in tasks], done,
                     [_expected_cost(what, *key) for what, key, _, _ in tasks])
    return StudyPlan(group, primary, finish)


def _expected_cost(what: str, kind: str, ctrl: str, initial: str) -> float:
    """A job's expected time (:func:`.cases.expected_cost`): series-only runs and the damping labels are short."""
    if what == "damping":
        return 0.2
    return expected_cost(ctrl, initial) * (0.2 if what == "series" else 1.0)


def _settings_record(settings: dict[str, Any], t_record: float) -> dict[str, Any]:
    """The simulation settings in the scenario's names: ``integrator``, ``dt`` (the method's
    step option, :data:`flexdamp.scenario.DT_OPTION`), any other option under its own name."""
    sim = dict(settings)
    method, options = sim.pop("method"), sim.pop("options")
    opts = dict(options) if isinstance(options, dict) else dataclasses.asdict(options)
    opts = {k: v for k, v in opts.items() if v is not None}
    sim = {"integrator": method, **sim}
    if DT_OPTION.get(method) in opts:
        sim["dt"] = opts.pop(DT_OPTION[method])
    sim.update(opts)
    sim["t_record"] = t_record
    if t_record > 0:
        sim["series_dt"] = min(SERIES_DT, sim["out_dt"])  # the figures' series runs (plan_study)
    return sim


def diff_results(old: Any, new: Any, rtol: float = 1e-6, atol: float = 1e-12, path: str = "") -> list[tuple[str, Any, Any]]:
    """Every leaf of two results.json trees that differs beyond ``rtol`` (numbers) or at all (others).

    List entries are matched by index, except lists of records with an ``id`` key (matched by id).
    """
    out: list[tuple[str, Any, Any]] = []
    if isinstance(old, dict) and isinstance(new, dict):
        for k in sorted(set(old) | set(new)):
            p = f"{path}.{k}" if path else k
            if k not in old:
                out.append((p, None, new[k]) if not isinstance(new[k], (dict, list)) else (p, "(absent)", "(added)"))
            elif k not in new:
                out.append((p, old[k], None) if not isinstance(old[k], (dict, list)) else (p, "(present)", "(removed)"))
            else:
                out += diff_results(old[k], new[k], rtol, atol, p)
        return out
    if isinstance(old, list) and isinstance(new, list):
        if all(isinstance(x, dict) and "id" in x for x in old + new):
            return diff_results({x["id"]: x for x in old}, {x["id"]: x for x in new}, rtol, atol, path)
        for i in range(max(len(old), len(new))):
            p = f"{path}[{i}]"
            if i >= len(old):
                out.append((p, "(absent)", "(added)"))
            elif i >= len(new):
                out.append((p, "(present)", "(removed)"))
            else:
                out += diff_results(old[i], new[i], rtol, atol, p)
        return out
    num = (int, float)
    if isinstance(old, num) and isinstance(new, num) and not isinstance(old, bool) and not isinstance(new, bool):
        if abs(new - old) > atol + rtol * max(abs(old), abs(new)):
            out.append((path, old, new))
        return out
    if old != new:
        out.append((path, old, new))
    return out
