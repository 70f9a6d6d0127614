"""The second study table: the four actuators under controllers you could build, on a truth model.

Each actuator system is designed on the study's 4-element model (as Table 1) and run on a finer
"truth" beam (:data:`TRUTH_ELEMENTS` elements, 1 % modal damping, :mod:`.spillover`) with the
amplifier current limit of the realism table (``I_max = V_max / (4 R_a)``, :func:`.realism.current_limit`),
from the study's mode-1 initial condition of the truth model, under (:data:`CONTROLLERS`):

* ``lqr``: the study's full-state LQR (the truth read at the design's coordinates, ``K T``);
* ``lqg``: the same LQR on a Kalman estimate from two sensors per actuator location
  (:func:`flexdamp.plant.sensors.location_sensors`: the highest node's displacement and the actuator's
  strokes, each at its kind's default noise) with the scenario's process and voltage noise;
* ``collocated``: DVF (each motor fed its shaft speed) for the inertial actuators, IFF (leaky
  integral of each motor's current) for the truss links, root-locus gains;
* ``digital``: the LQR sampled at :data:`SAMPLE_RATE` with a zero-order hold and a one-sample
  computational delay (:data:`DELAY`), with the same current limit, exact hold by hold
  (:mod:`flexdamp.simulate.sampled_limit`: the limit acts within a hold; its switches are located
  on the matrix-exponential solution). The hold-by-hold Radau path (:mod:`flexdamp.simulate.sampled_ode`)
  models the same loop at about 0.8 s of Radau per 10 ms hold on the 8-element truth model, hours per row.

Beside them, ``ideal``: the study's own case (4-element model, no damping, no current limit, exact
engine), the ranking the findings test against. A loop whose linear part is unstable on the truth
model (stability margin <= 0) is not simulated: its indices are infinite.

Stability margin: ``-max Re lambda`` (1/s) of the unsaturated truth loop (with the compensator's
states); for the digital loop ``-ln(rho) f_s`` with ``rho`` the spectral radius of the sample map
(the same decay rate per second). Peak stroke: the largest proof-mass travel or link length change
(m) on the recorded series (every :data:`SERIES_DT`); a reaction wheel has none.
"""

from __future__ import annotations

import time
from typing import Any, Callable

import numpy as np
import pandas as pd

from ..actuators import display_name
from ..plant import Plant
from ..plant.sensors import location_sensors
from ..scenario import Scenario
from ..simulate.sampled import sampled_margin
from .cases import prepare, run_case
from .findings import INERTIAL
from .parallel import run_jobs
from .realism import current_limit
from .spillover import _loop_matrix, carry_over, run_truth_case, spillover_row, truth_plant

__all__ = ["CONTROLLERS", "TRUTH_ELEMENTS", "SAMPLE_RATE", "DELAY", "RTOL", "SERIES_DT", "PRACTICAL_COLUMNS",
           "collocated_law", "practical_table", "practical_findings", "spillover_section", "report_blocks"]

#: The controllers of the table, in its order (``ideal`` is the study's case beside them).
CONTROLLERS = ("lqr", "lqg", "collocated", "digital")
#: Elements of the truth beam: twice the design's 4, the coarsest truth with modes the design never saw
#: (8 more beam modes; the next-higher modes are where spillover acts). Measured on a loaded 2-core
#: machine (each of the two processes at about 16 % of a core): the whole table 1463 s, a row 0.4 s
#: (the exact ideal run) to 732 s (the proof mass's LQG, 76 states, on Radau); 16 elements doubles
#: the states and the dense Radau steps cost about eight times as much.
TRUTH_ELEMENTS = 8
#: The digital controller's rate (Hz): 100 samples a second, about 120 per period of the first beam mode
#: (0.86 Hz) and 9 per period of the fourth design mode (11 Hz); a 10 ms control cycle.
SAMPLE_RATE = 100.0
#: Whether the digital controller has a one-sample computational delay (it computes during the cycle).
DELAY = True
#: Radau's relative tolerance (as the realism table's).
RTOL = 1e-6
#: Output interval (s) of the recorded series the peak stroke is read from.
SERIES_DT = 1e-3
PRACTICAL_COLUMNS = ("actuator", "controller", "law", "J", "J_P_abs", "J_D", "peak_current_A", "peak_stroke_m",
                     "stability_margin", "unstable", "energy_audit", "ended_by", "integrator", "wall_time")


def collocated_law(kind: str) -> str:
    """``"dvf"`` for an inertial actuator (proof mass, reaction wheel), ``"iff"`` for the truss links."""
    return "dvf" if kind in INERTIAL else "iff"


def _law(kind: str, controller: str) -> str:
    return {"ideal": "lqr", "lqr": "lqr", "lqg": "lqg", "digital": "lqr"}.get(controller) or collocated_law(kind)


def stroke_rows(plant: Plant) -> np.ndarray:
    """Rows over the state of every proof-mass travel and link length change (m), ``(k, n)``."""
    rows = []
    for a, lab in zip(plant.actuators, plant.labels):
        if getattr(a, "motion", None) == "lateral":
            r = np.zeros(plant.n_states)
            r[plant.index(f"{lab}.{a.coordinate}")] = 1.0
            rows.append(r)
    for s in location_sensors(plant):
        if s.kind == "stroke" and s.target in plant.outputs:
            rows.append(s.row(plant)[0])
    return np.array(rows).reshape(len(rows), plant.n_states)


def _margin(scenario: Scenario, kind: str, nodes, controller: str, truth_elements: int) -> float:
    design_plant, design = prepare(scenario, kind, nodes, controller=_law(kind, controller))
    truth = truth_plant(scenario, kind, nodes, truth_elements)
    ctrl = carry_over(design_plant, design, truth, truth_elements // scenario.beam_params.n_elements.value)
    if controller == "digital":
        return sampled_margin(truth.A, truth.B, ctrl, SAMPLE_RATE, DELAY)
    return float(-np.linalg.eigvals(_loop_matrix(truth, ctrl)).real.max())


def _job(scenario: Scenario, kind: str, nodes, controller: str, truth_elements: int, I_max: float):
    """The row of one (actuator, controller): margin first, the run if the loop is stable."""

    def go() -> dict[str, Any]:
        start = time.perf_counter()
        law = _law(kind, controller)
        row: dict[str, Any] = {"actuator": kind, "controller": controller, "law": law}
        if controller == "ideal":
            res = run_case(scenario, kind, nodes, "mode1")
            plant, design = res.plant, res.design
            row["stability_margin"] = float(-np.linalg.eigvals(plant.A - plant.B @ design.K).real.max())
        else:
            row["stability_margin"] = _margin(scenario, kind, nodes, controller, truth_elements)
            if not row["stability_margin"] > 0:
                row.update(unstable=True, wall_time=time.perf_counter() - start,
                           ended_by="not run: the truth loop's linear part is unstable")
                return row
            if controller == "digital":  # exact holds with the current limit (:mod:`~flexdamp.simulate.sampled_limit`)
                kw = {"sample_rate": SAMPLE_RATE, "delay": DELAY, "hardware": {"current_limit": I_max}}
            else:
                kw = {"method": "radau", "options": {"rtol": RTOL}, "hardware": {"current_limit": I_max}}
            res = run_truth_case(scenario, kind, nodes, "mode1", truth_elements, controller=law, out_dt=SERIES_DT, **kw)
            plant = res.plant
        r, st = res.result, res.result.stats
        S = stroke_rows(plant)
        row.update({"J": r.indices.J, "J_P_abs": r.indices.J_P_abs, "J_D": r.indices.J_D,
                    "peak_current_A": st.peak_current_A if st.peak_current_A is not None
                    else float(np.abs(r.current).max()),
                    "peak_stroke_m": float(np.abs(r.x @ S.T).max()) if S.shape[0] else None,
                    "unstable": False, "energy_audit": r.energy_audit,
                    "ended_by": r.ended_by + (" + exact tail" if r.tail_added else ""),
                    "integrator": r.integrator, "wall_time": time.perf_counter() - start})
        return row
    return go


def practical_table(scenario: Scenario, truth_elements: int = TRUTH_ELEMENTS, jobs: int = 1,
                    progress: Callable[[str, int, int], None] | None = None) -> pd.DataFrame:
    """Every study case under ``ideal`` and :data:`CONTROLLERS` (see the module docstring), on up to
    ``jobs`` processes (:func:`.parallel.run_jobs`).

    Returns
    -------
    pandas.DataFrame
        :data:`PRACTICAL_COLUMNS`: the indices (J, J_P_abs in J, J_D in J s), the peak current (A) and
        stroke (m), the stability margin (1/s), whether the truth loop is unstable (then no indices),
        the energy audit, how the run ended, the integrator and the wall time (s).
    """
    I_max = current_limit(scenario)
    plan = [(c.actuator, c.nodes, ctrl) for c in scenario.cases() for ctrl in ("ideal",) + CONTROLLERS]
    tasks = [_job(scenario, kind, nodes, ctrl, truth_elements, I_max) for kind, nodes, ctrl in plan]
    finished = [0]

    def done(i: int, _: Any) -> None:
        finished[0] += 1
        if progress is not None:
            progress(f"{plan[i][0]} {plan[i][2]}", finished[0], len(plan))

    costs = [{"ideal": 0.05, "lqr": 1.0, "lqg": 3.0, "collocated": 2.0, "digital": 2.0}[c] for _, _, c in plan]
    rows = run_jobs(tasks, jobs, done, costs=costs)
    return pd.DataFrame(rows, columns=list(PRACTICAL_COLUMNS))



def _ranking(t: pd.DataFrame, controller: str, index: str) -> list[str]:
    """Actuators from best (smallest ``index``) to worst; an unstable loop last."""
    g = t[t["controller"] == controller]
    key = [(bool(u) or v is None or not np.isfinite(v), v if v is not None and np.isfinite(v) else 0.0, k)
           for k, v, u in zip(g["actuator"], g[index], g["unstable"].fillna(False))]
    return [k for *_, k in sorted(key)]


def practical_findings(table: pd.DataFrame, index: str = "J_D") -> list[dict[str, Any]]:
    """Generated from the table: the best actuator under each realistic controller, and whether the
    ideal (study) ranking on ``index`` survives each (an unstable loop ranks last)."""
    t = table.astype(object).where(pd.notna(table), None)
    ideal = _ranking(t, "ideal", index)
    out = []
    bests = {}
    for c in CONTROLLERS:
        rank = _ranking(t, c, index)
        unstable = [k for k, u in zip(t[t["controller"] == c]["actuator"], t[t["controller"] == c]["unstable"]) if u]
        bests[c] = rank[0]
        same = rank == ideal
        text = (f"Under {c} on the truth model, by {index}: " + " < ".join(display_name(k) for k in rank)
                + (f" ({', '.join(display_name(k) for k in unstable)} unstable)" if unstable else "")
                + f"; the study's ranking ({' < '.join(display_name(k) for k in ideal)}) "
                + ("survives." if same else "does not survive."))
        out.append({"id": f"ranking_{c}", "controller": c, "index": index, "ranking": rank, "ideal_ranking": ideal,
                    "unstable": unstable, "ranking_survives": same, "best": rank[0], "text": text})
    overall = set(bests.values())
    realistic = ", ".join(f"{c}: {display_name(k)}" for c, k in bests.items())
    if len(overall) == 1:
        verdict = (f"{display_name(next(iter(overall)))} is the best actuator by {index} under every realistic controller "
                   f"({', '.join(CONTROLLERS)}); under the study's idealised LQR it is {display_name(ideal[0])}.")
    else:
        verdict = (f"No one actuator is best by {index} under every realistic controller ({realistic}); under the "
                   f"study's idealised LQR it is {display_name(ideal[0])}.")
    survives = all(f["ranking_survives"] for f in out)
    n_surv = sum(f["ranking_survives"] for f in out)
    out.insert(0, {"id": "best_realistic", "index": index, "best": bests, "ideal_best": ideal[0], "text": verdict})
    t1 = study_ranking(index)
    t1_text = (f" (Clark's own Table 1 ranks mode 1 by {index}: {' < '.join(display_name(k) for k in t1)}; ours "
               f"{'agrees' if t1 == ideal else 'differs'}.)") if t1 else ""
    out.insert(1, {"id": "ranking_survives", "index": index, "ranking_survives": survives, "table1_ranking": t1,
                   "text": f"The study's ranking by {index} (the idealised run: {' < '.join(display_name(k) for k in ideal)}) "
                           f"survives under {n_surv} of the {len(CONTROLLERS)} realistic controllers.{t1_text}"})
    return out


def study_ranking(index: str = "J_D", initial: str = "mode1") -> list[str]:
    """The actuators from best to worst by ``index`` in Clark's own Table 1 (``[]`` without that column)."""
    from .reference import table1

    t = table1()
    if index not in t.columns:
        return []
    t = t[t["initial"] == initial].sort_values(index)
    return list(t["actuator"])


def spillover_section(scenario: Scenario, truth_elements: int = 40) -> pd.DataFrame:
    """:func:`.spillover.spillover_row` of every case under lqr, lqg and its collocated law on a
    ``truth_elements`` truth model (linear algebra only: no run)."""
    rows = []
    for c in scenario.cases():
        for ctrl in ("lqr", "lqg", collocated_law(c.actuator)):
            rows.append(spillover_row(scenario, c.actuator, ctrl, truth_elements, c.nodes))
    return pd.DataFrame(rows)


def report_blocks(practical: dict[str, Any]) -> list[tuple]:
    """The report's section (from the results tree's ``practical``): heading, settings, table, findings,
    and the spillover table if present."""
    from .tables import fmt

    def _f(v: Any, digits: int = 3) -> str:
        return "-" if v is None else fmt(v, digits)

    s = practical["settings"]
    B: list[tuple] = [
        ("h", 2, "Controllers you could build: the second table"),
        ("p", f"Each actuator system designed on the study's {s['design_elements']}-element model and run on a "
              f"{s['truth_elements']}-element truth beam with {s['damping']:g} modal damping and the amplifier "
              f"current limit {s['current_limit_A']:.3g} A, from mode 1 (Radau, rtol {s['rtol']:g}). lqr: the "
              "study's full-state LQR; lqg: the LQR on a Kalman estimate from two sensors per actuator location "
              f"({s['sensors']}); collocated: DVF for the inertial actuators, IFF for the truss links (root-locus "
              f"gains); digital: the LQR sampled at {s['sample_rate_hz']:g} Hz, zero-order hold"
              + (", one-sample delay" if s["delay"] else "") + ". ideal: the study's own case (Table 1's mode-1 "
              "run). Stability margin: -max Re lambda of the truth loop's linear part (digital: -ln(rho) f_s of "
              "its sample map), 1/s; an unstable loop is not run. The digital rows run exact hold by hold with the "
              "current limit (its switches located within each hold on the matrix-exponential solution). "
              f"Cost: {s['wall_time']:.0f} s of run time summed over the rows."),
        ("table", ["actuator", "controller", "law", "J", "J_P_abs (J)", "J_D (J s)", "peak current (A)",
                   "peak stroke (m)", "margin (1/s)", "ended by"],
         [[display_name(r["actuator"]), r["controller"], r["law"], _f(r["J"]), _f(r["J_P_abs"]), _f(r["J_D"]),
           _f(r["peak_current_A"]), _f(r["peak_stroke_m"]), _f(r["stability_margin"]),
           "unstable" if r["unstable"] else (r["ended_by"] or "-")] for r in practical["rows"]]),
    ]
    B += [("p", f["text"]) for f in practical["findings"]]
    sp = practical.get("spillover")
    if sp:
        B.append(("h", 3, "Robustness to unmodelled modes"))
        B.append(("p", f"The same designs on a {sp['truth_elements']}-element truth beam (linear loop only, no "
                       "run): the truth loop's stability margin beside the design model's, and the least closed-loop "
                       "damping ratio of the residual modes (the beam modes the design never saw)."))
        B.append(("table", ["actuator", "controller", "design margin (1/s)", "truth margin (1/s)", "unstable",
                            "least residual zeta", "at mode", "zeta mode 1"],
                  [[display_name(r["actuator"]), r["controller"], _f(r["design_margin"]), _f(r["truth_margin"]),
                    "yes" if r["unstable"] else "no", _f(r["residual_zeta_min"]), str(r["residual_mode_min"]),
                    _f(r["zeta_1"])] for r in sp["rows"]]))
        bad = [f"{display_name(r['actuator'])} {r['controller']}" for r in sp["rows"] if r["unstable"]]
        B.append(("p", ("Unstable on the truth model: " + ", ".join(bad) + ".") if bad
                  else "Every design stays stable on the truth model."))
    return B


def practical_results(table: pd.DataFrame, scenario: Scenario, truth_elements: int,
                      spillover: pd.DataFrame | None = None, spill_elements: int | None = None) -> dict[str, Any]:
    """The results tree's ``practical`` entry: settings, rows (with ids), findings, spillover."""
    from ..scenario import ScenarioBuilder
    from .spillover import TRUTH_DAMPING

    s = ScenarioBuilder(scenario).control_settings()
    rows = [dict(r, id=f"{r['actuator']}|{r['controller']}") for r in
            table.astype(object).where(pd.notna(table), None).to_dict(orient="records")]
    out = {"settings": {"truth_elements": truth_elements, "design_elements": scenario.beam_params.n_elements.value,
                        "damping": TRUTH_DAMPING, "current_limit_A": current_limit(scenario), "rtol": RTOL,
                        "sample_rate_hz": SAMPLE_RATE, "delay": DELAY, "initial": "mode1",
                        "sensors": f"the highest node's displacement and the actuator's strokes, default noise times "
                                   f"{s.noise_scale:g}; process noise {s.process_noise:g} N^2 s/kg, voltage noise "
                                   f"{s.voltage_noise:g} V^2 s",
                        "wall_time": float(np.nansum(table["wall_time"].astype(float)))},
           "rows": rows, "findings": practical_findings(table)}
    if spillover is not None:
        out["spillover"] = {"truth_elements": spill_elements,
                            "rows": [dict(r, id=f"{r['actuator']}|{r['controller']}")
                                     for r in spillover.astype(object).where(pd.notna(spillover), None)
                                     .to_dict(orient="records")]}
    return out
