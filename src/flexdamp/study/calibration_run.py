"""The whole calibration (``flexdamp calibrate``): the fit, every reading switch, the cells no
fitted set reproduces (and a refit with them down-weighted), Table 1's consistency and the
velocity-authority bound, as one JSON-ready record plus CSV tables."""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any, Callable, Sequence

import pandas as pd

from .bounds import INERTIAL_KINDS, jd_lower_bound
from .calibration_record import report_blocks  # noqa: F401  (its home before the record shipped)
from .calibrate import DEFAULT_PARAMS, PARAMS, Calibration, Model, Reading, calibrate, cell_table, figure_of_merit
from .cases import prepare
from .consistency import energy_feasibility, superposition, text_vs_table
from .reference import table1

__all__ = ["run_calibration", "UNREPRODUCIBLE_LOG10", "bound_table"]

#: A cell is "not reproduced" when no fitted set (any reading) brings it within this |log10 ratio| (a factor 2).
UNREPRODUCIBLE_LOG10 = math.log10(2.0)
#: unreproducible.csv's columns (its header, and its columns file, even when every cell is reproduced)
UNREPRODUCIBLE_COLUMNS = ("actuator", "initial", "index", "best_abs_log10_ratio", "best_factor", "reason")


def bound_table(model: Model, values: dict[str, float]) -> pd.DataFrame:
    """Velocity-authority lower bound on J_D (:mod:`.bounds`) per inertial cell of Table 1 (single-mode
    and all-mode) at ``values``: ``J_D_bound`` (cycle-averaged) and ``J_D_bound_strict`` (pointwise)."""
    sc = model.scenario_for(values)
    rows = []
    ref = table1().set_index(["actuator", "initial"])
    for kind in model.kinds:
        if kind not in INERTIAL_KINDS:
            continue
        plant, _ = prepare(sc, kind, model._nodes[kind])
        for initial in ("mode1", "mode2", "mode3", "all"):
            b = jd_lower_bound(plant, "all" if initial == "all" else int(initial[-1]), sc.initial_energy(initial))
            study = float(ref.loc[(kind, initial), "J_D"])
            rows.append({"actuator": kind, "initial": initial, "J_D_bound": b["bound"],
                         "J_D_bound_strict": b["bound_strict"], "J_D_study": study,
                         "study_below_bound": bool(study < b["bound"]),
                         "study_below_strict_bound": bool(study < b["bound_strict"]), "c": b["c"], "omega": b["omega"]})
    return pd.DataFrame(rows)


def _reason(kind: str, initial: str, index: str, sup: pd.DataFrame, energy: pd.DataFrame,
            bounds: pd.DataFrame) -> str:
    reasons = []
    if index == "J_P":
        e = energy[(energy.actuator == kind) & (energy.initial == initial)]
        if len(e) and not bool(e.iloc[0]["regenerating_possible"]) and kind in INERTIAL_KINDS + ("planar_truss_proof_mass",):
            reasons.append(f"Table 1's J_P {e.iloc[0]['J_P_table1']:.4g} J > E0 {e.iloc[0]['E0']:.4g} J: under |net| its motors "
                           f"would have drawn net energy (copper loss {e.iloc[0]['J_R_if_drawing']:.4g} J), which an "
                           "inertial actuator's motors, regenerating on our model, do not")
        elif len(e) and "copper_ratio" in e and abs(math.log10(max(e.iloc[0]["copper_ratio"], 1e-12))) > 1:
            reasons.append(f"implied copper loss {e.iloc[0]['implied_J_R_nearest_model']:.4g} J is "
                           f"{e.iloc[0]['copper_ratio']:.3g}x the model's")
    if initial == "all":
        s = sup[(sup.actuator == kind) & (sup["index"] == ("J_R" if index == "J_P" else index))]
        if len(s):
            r = float(s.iloc[0]["ratio"])
            if not bool(s.iloc[0]["possible"]):
                reasons.append("the 'all' entry is outside what any superposition of the single-mode entries allows")
            elif abs(math.log10(r)) > UNREPRODUCIBLE_LOG10:
                reasons.append(f"the 'all' entry is {r:.3g}x what the single-mode entries imply by superposition")
    if index == "J_D" and len(bounds):
        b = bounds[(bounds.actuator == kind) & (bounds.initial == initial)]
        if len(b) and bool(b.iloc[0]["study_below_bound"]):
            reasons.append(f"J_D below the velocity-authority bound {b.iloc[0]['J_D_bound']:.4g} J s")
    if index == "J_D" and kind in ("planar_truss", "planar_truss_proof_mass") and initial in ("mode1", "mode2"):
        t = table1().set_index(["actuator", "initial"])
        if t.loc[(kind, "mode2"), "J_D"] > t.loc[(kind, "mode1"), "J_D"]:
            reasons.append("mode 2 damped worse than mode 1 in Table 1 (against Sec. 7.1's text)")
    return "; ".join(reasons) or "no fitted set brings it within a factor 2 (no structural reason found)"


def run_calibration(params: Sequence[str] = DEFAULT_PARAMS, reading: Reading = Reading(), *,
                    scenario: str | Path | None = None, n_starts: int = 3, downweight: float = 0.1,
                    readings: bool = True, confirm: bool = True, profile: int = 0,
                    on_step: Callable[[str], None] | None = None) -> tuple[dict[str, Any], dict[str, pd.DataFrame],
                                                                           Calibration]:
    """Run everything; returns ``(record, tables, main_calibration)``.

    ``profile`` points per fitted constant (0: none) add its profile (:func:`.calib_profile.profile_scan`,
    ``profile.csv``) at the main fit's optimum, under its reading.
    """
    step = on_step or (lambda s: None)
    t0 = time.perf_counter()
    model = Model(params, scenario)
    step("fit (chosen reading)")
    main = calibrate(params, reading, model=model, n_starts=n_starts, confirm=confirm)
    # ---- reading switches: J 1/2 and J_D total/beam by refitting (Lyapunov); J_P on the saturated runs
    switch_rows = []
    fits: dict[str, Calibration] = {reading.key: main}
    if readings:
        for half in (True, False):
            for jd in ("total", "beam"):
                r = Reading(half, reading.J_P, jd)
                if r.key not in fits:
                    step(f"fit ({r.label})")
                    fits[r.key] = calibrate(params, r, model=model, n_starts=n_starts, confirm=False)
    for key, cal in fits.items():
        switch_rows.append({"reading": cal.reading.compared_label(False), "key": key, "fom_unsaturated": cal.fom["overall"],
                            **{f"fom_{k}": v for k, v in cal.fom["per_index"].items()},
                            **{n: cal.values.get(n) for n in params if PARAMS[n].lyapunov}})
    if main.saturated_raw is not None:
        raw = main.saturated_raw
        for jp in ("abs", "net"):
            r = Reading(main.reading.J_half, jp, main.reading.J_D)
            c = cell_table(raw, r, saturated=True)
            switch_rows.append({"reading": f"{main.reading.label} -> J_P {'absolute' if jp == 'abs' else '|net|'} "
                                           "(saturated runs at the optimum)", "key": f"{main.reading.key}|sat|JP{jp}",
                                "fom_saturated": figure_of_merit(c)["overall"],
                                **{f"fom_{k}": v for k, v in figure_of_merit(c)["per_index"].items()}})
    switches = pd.DataFrame(switch_rows)
    best_key = min(fits, key=lambda k: fits[k].fom["overall"])
    # ---- consistency and bounds at the fitted constants
    step("consistency")
    grams = model.grams({n: v for n, v in main.values.items() if PARAMS[n].lyapunov})
    sup = superposition(grams, reading.J_half, reading.J_D)
    cells_fit = model.cells({n: v for n, v in main.values.items() if PARAMS[n].lyapunov})
    energy = energy_feasibility(cells_fit)
    bounds = bound_table(model, main.values)
    # ---- cells no fitted set reproduces: |log10 ratio| over every reading's fit
    lr = pd.concat([c.cells.assign(reading=k) for k, c in fits.items()])
    best_cell = lr.groupby(["actuator", "initial", "index"], sort=False)["log10_ratio"].apply(lambda s: s.abs().min())
    bad = best_cell[best_cell > UNREPRODUCIBLE_LOG10]
    unrepro = [{"actuator": a, "initial": i, "index": x, "best_abs_log10_ratio": float(v),
                "best_factor": float(10 ** v), "reason": _reason(a, i, x, sup, energy, bounds)}
               for (a, i, x), v in bad.items()]
    weights = {(u["actuator"], u["initial"], u["index"]): downweight for u in unrepro}
    down = None
    if unrepro and downweight != 1.0:
        step(f"refit with {len(unrepro)} cells down-weighted to {downweight:g}")
        down = calibrate(params, reading, model=model, n_starts=n_starts, confirm=confirm, weights=weights)
    record = {
        "format": "flexdamp-calibration/1",
        "main": main.summary(),
        "reading_switches": switches.to_dict("records"),
        "best_reading": fits[best_key].reading.compared_label(False),
        "unreproducible": unrepro,
        "unreproducible_threshold_log10": UNREPRODUCIBLE_LOG10,
        "downweighted": None if down is None else {**down.summary(), "weight": downweight},
        "consistency": {"superposition": sup.to_dict("records"), "energy": energy.to_dict("records"),
                        "text_vs_table": text_vs_table()},
        "bounds": bounds.to_dict("records"),
        "seconds": time.perf_counter() - t0,
    }
    tables = {"calibration_cells.csv": main.cells, "reading_switches.csv": switches,
              "superposition.csv": sup, "energy.csv": energy, "bounds.csv": bounds,
              "unreproducible.csv": pd.DataFrame(unrepro, columns=list(UNREPRODUCIBLE_COLUMNS))}
    if main.saturated is not None:
        tables["calibration_saturated.csv"] = main.saturated
    if down is not None:
        tables["calibration_downweighted_cells.csv"] = down.cells
    if profile:
        from .calib_profile import profile_scan

        step(f"profiles ({profile} points per constant)")
        fitted = {n: v for n, v in main.values.items() if PARAMS[n].lyapunov}
        tables["profile.csv"] = profile_scan(model, fitted, reading, points=profile)
        record["seconds"] = time.perf_counter() - t0
    return record, tables, main
