"""Run the study's cases: one actuator system from one initial condition, or all of them."""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import partial
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

import numpy as np
import pandas as pd

from ..control import (Compensator, LQRDesign, NotDetectableError, NotStabilizableError, PlantScaleError,
                       RiccatiAccuracyError, get_controller)
from ..plant import Plant, deflate_rigid_body
from ..simulate import SimulationResult, modal_initial_state, simulate
from ..scenario.params import ScenarioError
from .parallel import Ticker, run_jobs
from .reference import TABLE1_JP_COLUMN, with_table1
from ..scenario import CaseSpec, Scenario, ScenarioBuilder

__all__ = ["relative_change", "CaseResult", "REST", "prepare", "run_case", "iter_compare", "compare", "ROW_COLUMNS", "RESULT_COLUMNS",
           "TABLE1_COLUMNS"]

#: The initial condition "at rest" of a run a disturbance starts (``run_case(..., disturbance=...)``).
REST = "rest"

#: The one column schema of every results table (``table1.csv``, ``compare.csv``, sweep
#: results), in this order. Each J_P column names its variant: ``J_P_net`` (``int sum V i dt``),
#: ``J_P_drawn`` (each motor's positive power only), ``J_P_abs`` (``int sum |V i| dt``). ``saturated_time``
#: (s) is the time with any motor at its voltage limit (with hardware limits: held off its command by any
#: limit), over the whole run (the one
#: saturation figure: a percentage would depend on how long a run was stepped).
#: ``peak_voltage`` (V) is the largest applied voltage (at most the limit), ``peak_current`` (A) the largest
#: armature current (see :attr:`flexdamp.simulate.SimulationResult.peak_current`). ``ended_with_tail``
#: says whether the indices run to t = inf (the exact remainder added) and ``notes`` what qualifies a
#: row's numbers (a lower bound, indices truncated at ``t_end``), as ``simulate`` prints them.
RESULT_COLUMNS = (
    "actuator", "nodes", "controller", "initial", "J", "J_P_net", "J_P_drawn", "J_P_abs", "J_D", "J_R", "E0",
    "peak_voltage", "peak_current", "saturated_time", "time_to_1pct", "energy_audit", "riccati_residual", "ended_by", "t_end",
    "integrator", "ended_with_tail", "notes",
)
#: Table 1's values and the ratios ours / Table 1 (after :data:`RESULT_COLUMNS` where a table has them).
TABLE1_COLUMNS = ("J_table1", "J_P_table1", "J_D_table1", "J_ratio", f"{TABLE1_JP_COLUMN}_ratio", "J_D_ratio")
#: One run's row: :data:`RESULT_COLUMNS` and its wall time (s; not deterministic, so not in table1.csv).
ROW_COLUMNS = RESULT_COLUMNS + ("wall_time",)

#: What each column of a results table is, ``column: (unit, description)``: the one dictionary a results
#: CSV's ``*_columns.csv`` is written from (:func:`columns_frame`; a CSV keeps no units).
COLUMNS: dict[str, tuple[str, str]] = {
    "actuator": ("", "actuator type (a name of flexdamp.actuators)"),
    "nodes": ("", "beam nodes the units sit on (comma-separated)"),
    "controller": ("", "the controller's name (lqr: the study's Q I, R I)"),
    "initial": ("", "initial condition: modeN, all (every modelled mode at 20 J), a list of modes, or rest; in the "
                    "3-D study bending_y_mode1, bending_z_mode1 or torsion_mode1 (that motion's first mode)"),
    "J": ("-", "the LQR cost 1/2 int (x'Qx + V'RV) dt of the applied voltages, Q and R the study's (no unit)"),
    "J_P_net": ("J", "int sum_k V_k i_k dt: net electrical energy, negative where the motors regenerate"),
    "J_P_drawn": ("J", "sum_k int max(V_k i_k, 0) dt: what the motors' supplies deliver if they take nothing back"),
    "J_P_abs": ("J", "int sum_k |V_k i_k| dt: absolute electrical energy (the variant beside Table 1's J_P)"),
    "J_D": ("J s", "int E dt: the time integral of the mechanical energy (lower: more damping)"),
    "J_R": ("J", "int sum_k R_a i_k^2 dt: copper loss"),
    "E0": ("J", "mechanical energy of the initial state"),
    "peak_voltage": ("V", "largest applied |V| of any motor (at most the voltage limit)"),
    "saturated_time": ("s", "time with any motor at its voltage limit, over the whole run (with hardware limits: "
                            "held off its command by any limit, the voltage, current or slew rate)"),
    "time_to_1pct": ("s", "first time the energy falls below 1 % of E0 (empty: not within the run)"),
    "energy_audit": ("-", "(E0 - E_end + J_P_net - J_R [- J_S - J_stop]) / E0 over the run: zero for an exact run"),
    "riccati_residual": ("-", "relative residual of the LQR's Riccati equation"),
    "ended_by": ("", "energy_tolerance, time_limit or invariant_set (the loop can no longer saturate: rest exact)"),
    "t_end": ("s", "simulated span"),
    "integrator": ("", "exact, rk2 or radau"),
    "wall_time": ("s", "wall-clock time of the run (not deterministic)"),
    "J_table1": ("-", "the study's Table 1 J"),
    "J_P_table1": ("J", "the study's Table 1 J_P"),
    "J_D_table1": ("J s", "the study's Table 1 J_D"),
    "J_ratio": ("-", "J / J_table1"),
    f"{TABLE1_JP_COLUMN}_ratio": ("-", f"{TABLE1_JP_COLUMN} / J_P_table1"),
    "J_D_ratio": ("-", "J_D / J_D_table1"),
    # other ratios are named X_vs_Y: X of this row / X of Y (never *_ratio, which is ours / Table 1)
    **{f"{k}_vs_planar": ("-", f"{k} of the 3-D model / {k} of the planar model")
       for k in ("J", "J_P_abs", "J_D")},
    **{f"{k}_vs_lqr": ("-", f"{k} under energy_lqr / {k} under lqr, same actuator and initial condition "
                            "(below 1: energy_lqr is better on it)") for k in ("J", "J_P_abs", "J_D")},
    **{f"{k}_vs_continuous": ("-", f"{k} of the sampled loop / {k} of the continuous loop, same actuator "
                                   "(inf: not run, diverged or did not settle)") for k in ("J", "J_P_abs", "J_D")},
    "rate_hz": ("Hz", "the controller's sample rate (zero-order hold; inf: the continuous loop)"),
    "complete": ("", "whether the run reached the set where it cannot saturate again, so J and J_D are exact to "
                     "t = inf"),
    "J_P_abs_complete": ("", "whether J_P_abs is exact too (false: energy was left at the time limit, so its "
                             "remainder is one-sided, a lower bound)"),
    "stability_margin": ("1/s", "-max Re lambda of the unsaturated loop (sampled: -ln(spectral radius) x the rate); "
                                "below 0: unstable"),
    "ended_with_tail": ("", "whether J, J_P_net, J_D and J_R include the exact remainder to t = inf (J_P_drawn and "
                            "J_P_abs then take each motor's net remainder on its side: a lower bound, see notes)"),
    "J_S": ("J", "structural dissipation int q'^T C q' dt of a damped structure"),
    "J_stop": ("J", "energy the end stops took"),
    "J_W": ("J", "work an external disturbance did on the structure"),
    "peak_current": ("A", "largest armature current |i| of any motor, at the run's steps and samples (the "
                          "exact tail's bounded below it, else notes say so; above V_max / R_a where a motor is "
                          "driven against its back-EMF)"),
    "peak_stroke": ("m", "largest proof-mass stroke |x| of a run with end stops"),
    "notes": ("", "what qualifies the row's numbers, or why they are missing (e.g. indices truncated at t_end, "
                  "not run, diverged)"),
    "rigid_labels": ("", "the modes whose closed-loop label is a rigid motion (bending ratio below 0.1: it resembles "
                         "the mode's shape but does not bend the beam), so their zeta_k is that motion's"),
    "case_id": ("", "a sweep case's id (a hash of its parameters)"),
    "error": ("", "why a case failed (empty: it ran)"),
    "case_seconds": ("s", "a sweep case's wall time, its runs together"),
    "host": ("", "the machine a sweep case ran on"),
    "parameter": ("", "the assumed constant a sensitivity variation moved"),
    "variation": ("", "the variation (its value), or default"),
    **{f"{k}_change": ("-", f"relative change of {k} from its default value, ({k} - default) / |default|"
                       + (" (negative: less drawn or more returned)" if k == "J_P_net" else ""))
       for k in ("J", "J_P_net", "J_D")},
}


def relative_change(value: float | None, base: float | None) -> float | None:
    """``(value - base) / |base|``: the relative change of an index from a reference run, signed as the
    index moves (a regenerating motor's ``J_P_net < 0`` returning more: negative); ``None`` when either is
    missing or ``base`` is 0. Every ``*_change`` column (sensitivity, realism, as built) is this."""
    if value is None or base is None or not base:
        return None
    return (value - base) / abs(base)


def columns_frame(columns: Iterable[str], parameters: dict[str, tuple[str, str]] | None = None,
                  own: dict[str, tuple[str, str]] | None = None) -> pd.DataFrame:
    """``column, unit, description`` of a results table's ``columns`` (:data:`COLUMNS`); ``zeta_k`` is the
    closed-loop damping ratio of locked mode k; any other column is a scenario parameter a sweep varied,
    described by ``parameters`` (``{dotted path: (unit, note)}``) where given. ``own``: a table's own
    columns (``{column: (unit, description)}``, e.g. a placement's rank), before the shared ones."""
    rows = []
    for c in columns:
        if own and c in own:
            unit, what = own[c]
        elif c in COLUMNS:
            unit, what = COLUMNS[c]
        elif parameters and c in parameters:
            unit, note = parameters[c]
            what = f"the swept scenario parameter {c}" + (f" ({note})" if note else "")
        elif c.startswith("zeta_") and c[5:].isdigit():
            unit, what = "-", f"closed-loop damping ratio of locked mode {c[5:]} (unsaturated loop)"
        else:
            unit, what = "", "a scenario parameter (its unit: flexdamp params)"
        rows.append({"column": c, "unit": unit, "description": what})
    return pd.DataFrame(rows, columns=["column", "unit", "description"])


def write_columns(csv: str | Path, frame: pd.DataFrame) -> Path:
    """Write ``frame`` (:func:`columns_frame`'s ``column, unit, description``) as ``<stem>_columns.csv``
    beside the CSV ``csv``: the units and meanings its header cannot carry. Returns its path."""
    from ..outputs import atomic_path

    path = Path(csv).with_name(f"{Path(csv).stem}_columns.csv")
    with atomic_path(path) as tmp:
        frame.to_csv(tmp, index=False, lineterminator="\n")
    return path


@dataclass(frozen=True)
class CaseResult:
    """One closed-loop run and its flat summary ``row`` (SI units; ``wall_time`` in s)."""

    kind: str
    nodes: list[int] | None
    initial: str
    plant: Plant
    design: LQRDesign | Compensator
    x0: np.ndarray
    result: SimulationResult
    row: dict[str, Any]


def design_controller(scenario: Scenario, plant: Plant, controller: str | None = None) -> LQRDesign:
    """The scenario's controller (or ``controller``, a name of :data:`flexdamp.control.CONTROLLERS`) for ``plant``."""
    name, field = (controller, "controller") if controller else (scenario.control.controller.value,
                                                                  "control.controller")
    try:
        chosen = get_controller(name, field)
    except ValueError as exc:
        raise ScenarioError(str(exc)) from None
    return chosen.design(plant, ScenarioBuilder(scenario).control_settings())


def prepare(scenario: Scenario, kind: str, nodes: list[int] | None = None, *,
            where: str = "nodes", controller: str | None = None) -> tuple[Plant, LQRDesign]:
    """Plant and controller design of ``kind`` on ``nodes``; ``ValueError`` naming the field on bad input.

    A free-floating beam (``beam.boundary = "free"``) is deflated to its zero-momentum
    subspace first (see :func:`flexdamp.plant.deflate_rigid_body`).
    """
    plant = ScenarioBuilder(scenario).plant(kind, nodes, where=where)
    if plant.boundary == "free":
        plant, _ = deflate_rigid_body(plant)
    try:
        design = design_controller(scenario, plant, controller)
    except NotStabilizableError as exc:
        raise ScenarioError(f"control: {kind} plant: {exc}") from None
    except (RiccatiAccuracyError, PlantScaleError, NotDetectableError) as exc:
        raise ScenarioError(f"control: {kind} plant: {exc}") from None
    return plant, design


def _sim_kwargs(scenario: Scenario, overrides: dict[str, Any]) -> dict[str, Any]:
    kw = scenario.simulation_kwargs()
    # None means "not given" (e.g. a CLI option left out); V_max = inf means "no limit"
    given = {k: v for k, v in overrides.items() if v is not None}
    if given.get("method", kw["method"]) != kw["method"]:
        kw["options"] = {}  # the scenario's options (its dt) belong to its own method
    if isinstance(given.get("options"), dict):
        given["options"] = {**kw["options"], **given["options"]}
    kw.update(given)
    return kw


def run_case(scenario: Scenario, kind: str, nodes: list[int] | None = None, initial: str = "mode1", *,
             prepared: tuple[Plant, LQRDesign] | None = None, controller: str | None = None,
             **sim_overrides: Any) -> CaseResult:
    """Simulate actuator system ``kind`` on ``nodes`` from initial condition ``initial``.

    Parameters
    ----------
    scenario : Scenario
    kind : str
        Actuator type, e.g. ``"proof_mass"``.
    nodes : list of int, optional
        Beam nodes; default the scenario's study case of that type.
    initial : str
        ``"mode1"``, ``"all"``, ``"1,3"``...; strain energy from ``[initial]`` (J); ``"rest"``
        (:data:`REST`): from rest, for a run started by a ``disturbance``.
    prepared : (Plant, LQRDesign), optional
        Reuse a plant and design (from :func:`prepare`) across initial conditions.
    controller : {"lqr", "energy_lqr"}, optional
        Override the scenario's ``control.controller``.
    **sim_overrides
        Keyword arguments of :func:`flexdamp.simulate.simulate` replacing the
        scenario's ``[simulation]`` (``method, options, t_max, V_max, ...``); ``None`` is
        ignored. A dict of ``options`` updates the scenario's for the same method; another
        ``method`` starts from its own defaults.
    """
    kw = _sim_kwargs(scenario, sim_overrides)
    plant, design = prepared if prepared is not None else prepare(scenario, kind, nodes, controller=controller)
    if initial == REST:  # a disturbance (sim_overrides' ``disturbance``) starts the motion
        x0 = np.zeros(plant.n_states)
    else:
        x0 = modal_initial_state(plant, scenario.initial_spec(initial), energy=scenario.initial_energy(initial))
    start = time.perf_counter()
    c = scenario.control
    m = plant.n_motors
    # J is always the study's index, whatever the controller minimised
    kw.setdefault("J_weights", (plant.state_weight(c.Q.value), c.R.value * np.eye(m)))
    result = simulate(plant, design, x0, **kw)
    wall = time.perf_counter() - start
    # the row names where the units sit, given or not (the class's own nodes: the root truss's 0...)
    row = case_row(kind, nodes_used(nodes, plant), initial,
                   controller or scenario.control.controller.value, result, design, wall)
    return CaseResult(kind, nodes, initial, plant, design, x0, result, row)


def case_row(kind: str, nodes: list[int] | None, initial: str, controller: str, result: SimulationResult, design,
             wall: float) -> dict[str, Any]:
    """One run's flat row (:data:`ROW_COLUMNS`): its summary, the design's Riccati residual (``None``
    for a design without one) and the wall time (s)."""
    s = result.summary()
    row: dict[str, Any] = {"actuator": kind, "nodes": ",".join(map(str, nodes)) if nodes else "", "initial": initial,
                           "controller": controller}
    for key in ROW_COLUMNS[4:]:
        if key in s:
            v = s[key]
            row[key] = float(v) if isinstance(v, (np.floating, float, int)) and not isinstance(v, bool) else v
    row["riccati_residual"] = None if design.residual is None else float(design.residual)
    row["ended_with_tail"] = bool(result.tail_added)
    row["notes"] = "; ".join(result.notes)
    row["wall_time"] = wall
    return {k: row.get(k) for k in ROW_COLUMNS}


def _selected(scenario: Scenario, kinds: Iterable[str] | None) -> list[CaseSpec]:
    cases = scenario.cases()
    if kinds is None:
        return cases
    kinds = list(kinds)
    unknown = [k for k in kinds if k not in {c.actuator for c in cases}]
    if unknown:
        raise ScenarioError(f"actuator: unknown actuator {unknown[0]!r}; available: "
                            f"{', '.join(sorted({c.actuator for c in cases}))}")
    return [c for c in cases if c.actuator in kinds]


def expected_cost(controller: str, initial: str) -> float:
    """A run's expected time (any scale), for the order runs start in (:func:`.parallel.run_jobs`): the
    energy-LQR runs saturate most and the all-mode runs switch most (on the default study its
    ten longest runs are energy-LQR or all-mode ones)."""
    return (3.0 if controller == "energy_lqr" else 1.0) * (2.0 if initial == "all" else 1.0)


def _compare_jobs(scenario: Scenario, kinds: Iterable[str] | None, initials: list[str],
                  controllers: Iterable[str] | None, sim_overrides: dict[str, Any]):
    """``(description, cost, job)`` per (case, controller, initial condition), ``job()`` its row; every
    plant and design built here, once per pair (a bad case fails before any run)."""
    controllers = list(controllers) if controllers is not None else [scenario.control.controller.value]
    out = []
    for i, case in enumerate(_selected(scenario, kinds)):
        for controller in controllers:
            prepared = prepare(scenario, case.actuator, case.nodes, where=f"study.cases[{i}].nodes",
                               controller=controller)
            for initial in initials:
                out.append((f"{case.actuator} {controller} {initial}", expected_cost(controller, initial),
                            partial(_row_of, scenario, case, initial, prepared, controller, sim_overrides)))
    return out


def nodes_used(nodes, plant: Plant) -> list[int]:
    """The nodes units sit on: ``nodes`` as given, or (none given) where the plant put them (the study case's,
    or the class's place: the root truss's 0, the tip truss's n), so that every table names them."""
    return list(nodes or ()) or list(plant.actuator_nodes)


def case_nodes(case, plant: Plant) -> list[int]:
    """The nodes a study case's units sit on (:func:`nodes_used` of its own)."""
    return nodes_used(case.nodes, plant)


def _row_of(scenario, case, initial, prepared, controller, sim_overrides) -> dict[str, Any]:
    return run_case(scenario, case.actuator, case_nodes(case, prepared[0]), initial, prepared=prepared,
                    controller=controller, **sim_overrides).row


def iter_compare(scenario: Scenario, kinds: Iterable[str] | None = None, initials: Iterable[str] | None = None,
                 controllers: Iterable[str] | None = None, **sim_overrides: Any) -> Iterator[dict[str, Any]]:
    """Yield one result row per (case, controller, initial condition); plant and design built once per pair."""
    initials = list(initials) if initials is not None else list(scenario.study.initials)
    for _, _, job in _compare_jobs(scenario, kinds, initials, controllers, sim_overrides):
        yield job()


def compare(scenario: Scenario, kinds: Iterable[str] | None = None, initials: Iterable[str] | None = None,
            progress: Callable[[str, int, int], None] | None = None,
            on_row: Callable[[dict[str, Any]], None] | None = None,
            controllers: Iterable[str] | None = None, jobs: int = 1, **sim_overrides: Any) -> pd.DataFrame:
    """Every actuator system of the scenario against every initial condition, with Table 1 beside.

    Parameters
    ----------
    scenario : Scenario
    kinds : iterable of str, optional
        Restrict to these actuator types.
    initials : iterable of str, optional
        Default the scenario's ``study.initials``.
    progress : callable, optional
        ``progress(description, done, total)`` after each run (e.g. ``"proof_mass lqr mode1"``).
    on_row : callable, optional
        Called with each row as soon as it is computed (e.g. to save partial results), in the
        order the runs finish.
    controllers : iterable of str, optional
        Controllers to run (``"lqr"``, ``"energy_lqr"``); default the scenario's.
    jobs : int
        Local processes for the runs (:func:`~flexdamp.study.parallel.run_jobs`).

    Returns
    -------
    pandas.DataFrame
        :data:`RESULT_COLUMNS`, :data:`TABLE1_COLUMNS` (Table 1's ``J, J_P, J_D`` and the
        ratios ours / Table 1), ``wall_time``; one row per run in the order of the cases,
        controllers and initial conditions, however they ran.
    """
    initials = list(initials) if initials is not None else list(scenario.study.initials)
    planned = _compare_jobs(scenario, kinds, initials, controllers, sim_overrides)
    tick = Ticker(progress, len(planned))

    def done(i: int, row: dict[str, Any]) -> None:
        if on_row is not None:
            on_row(row)
        tick(planned[i][0])

    rows = run_jobs([job for _, _, job in planned], jobs, done, costs=[cost for _, cost, _ in planned])
    return results_frame(rows)


def results_frame(rows: list[dict[str, Any]]) -> pd.DataFrame:
    """Result rows as a DataFrame with Table 1 beside (works for partial results)."""
    df = with_table1(pd.DataFrame(rows, columns=list(ROW_COLUMNS)))
    return df[list(RESULT_COLUMNS + TABLE1_COLUMNS) + ["wall_time"]]
