"""``results.json``, ``table1.csv``, ``report.md`` and ``report.html`` of a study run.

The report is rendered from the results tree only (the tree written as
``results.json``), so every number the report prints is in the JSON. The one
exception is the run time, which is not deterministic and stays out of the JSON
and the CSV (it is printed on a line starting ``Run time:``).
"""

from __future__ import annotations

import base64
import html
import platform
import re
from importlib import metadata
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pandas as pd

from ..actuators import display_name
from ..metrics import FAST_BENDING, RIGID_BENDING, is_rigid
from ..outputs import atomic_path, write_text
from .cases import COLUMNS, columns_frame, relative_change, write_columns
from .findings import FINDINGS_JP, SECOND_READINGS, THRESHOLDS, findings, jp_label
from .parallel import Ticker
from .reference import CONTROLLER_WORDS, TABLE1_JP_COLUMN, table1
from .results import SIG, StudyRun, dumps, to_jsonable
from .tables import fmt

__all__ = ["build_results", "write_outputs", "render_blocks", "to_markdown", "to_html", "sensitivity_sentence",
           "verdict_sentence"]

INDEX_COLS = ("J", "J_P_net", "J_P_drawn", "J_P_abs", "J_D")



def _id(*parts: str) -> str:
    return "|".join(parts)


def software() -> dict[str, str]:
    out = {"python": platform.python_version()}
    for pkg in ("flexdamp", "numpy", "scipy", "pandas", "matplotlib", "pydantic"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "?"
    return out


def _energy_lqr_gain(table: pd.DataFrame) -> list[dict[str, Any]]:
    """``J_vs_lqr``, ``J_P_abs_vs_lqr``, ``J_D_vs_lqr`` (energy_lqr / lqr: :data:`~.cases.COLUMNS`) per actuator and
    initial (what Sec. 7.2's controller buys)."""
    t = table.set_index(["actuator", "controller", "initial"])
    rows = []
    for (kind, ctrl, ini) in t.index:
        if ctrl != "energy_lqr" or (kind, "lqr", ini) not in t.index:
            continue
        a, b = t.loc[(kind, "lqr", ini)], t.loc[(kind, "energy_lqr", ini)]
        rows.append({"id": _id(kind, ini), "actuator": kind, "initial": ini,
                     **{f"{k}_vs_lqr": (b[k] / a[k]) if a[k] else None for k in ("J", "J_P_abs", "J_D")}})
    return rows


def _integrator_diff(table: pd.DataFrame, ref: pd.DataFrame) -> list[dict[str, Any]]:
    r = ref.set_index(["actuator", "controller", "initial"])
    rows = []
    for _, a in table.iterrows():
        key = (a["actuator"], a["controller"], a["initial"])
        if key not in r.index:
            continue
        b = r.loc[key]
        rows.append({"id": _id(*key), "actuator": key[0], "controller": key[1], "initial": key[2],
                     **{f"{k}_rel_diff": relative_change(a[k], b[k]) for k in INDEX_COLS}})
    return rows


def build_results(run: StudyRun, sens: pd.DataFrame | None = None) -> dict[str, Any]:
    """The whole results tree (JSON-ready; rounded to :data:`~flexdamp.study.results.SIG` digits)."""
    from .sensitivity import variation_tables

    sc = run.scenario
    table = run.table
    lqr = table[table["controller"] == run.primary]
    study = table1()
    rows = []
    for r in table.to_dict(orient="records"):
        r["id"] = _id(r["actuator"], r["controller"], r["initial"])
        rows.append(r)
    damping = []
    for (kind, ctrl), d in run.damping.items():
        for rec in d.drop(columns="eigenvalue").to_dict(orient="records"):
            # a real eigenvalue (zeta = 1) does not oscillate: its time constant 1/|lambda| says how slow it is
            tau = {f"time_constant_{k}_s": (1 / (2 * np.pi * rec[f"f_{k}_hz"]) if rec[f"zeta_{k}"] >= 1.0
                                            and rec[f"f_{k}_hz"] > 0 else None) for k in ("open", "closed")}
            damping.append({"id": _id(kind, ctrl, f"mode{int(rec['mode'])}"), "actuator": kind, "controller": ctrl,
                            **rec, **tau})
    riccati = {_id(k, c): float(run.runs[(k, c, i)].design.residual) for (k, c, i) in run.runs}
    audits = [abs(r["energy_audit"]) for r in rows if r["energy_audit"] is not None]
    out: dict[str, Any] = {
        "format": "flexdamp-study/1",
        "scenario": {"name": sc.meta.name, "description": sc.meta.description,
                     "parameters": [dict(p, id=p["parameter"]) for p in
                                    sc.provenance().assign(value=lambda d: d["value"].map(str)).to_dict("records")]},
        "simulation": {k: (v if not isinstance(v, float) or np.isfinite(v) else str(v)) for k, v in run.sim.items()},
        "jp_column_beside_table1": TABLE1_JP_COLUMN,
        "primary_controller": run.primary,
        "thresholds": dict(THRESHOLDS),
        "table": rows,
        "study_table1": [dict(r, id=_id(r["actuator"], r["initial"])) for r in study.to_dict("records")],
        "damping": damping,
        "open_loop_zero_eigenvalues": run.open_loop_zero_eigenvalues(),
        "findings": findings(lqr, study, FINDINGS_JP),
        "findings_jp": FINDINGS_JP,
        "energy_lqr_vs_lqr": _energy_lqr_gain(table),
        "diagnostics": {"riccati_residual": riccati, "riccati_residual_max": max(riccati.values()),
                        "energy_audit_max_abs": max(audits) if audits else None},
        "integrator_comparison": None,
        "sensitivity": None,
        "software": software(),
    }
    if run.as_built is not None:
        out["as_built"] = as_built_record(run)
    if run.reference is not None:
        diff = _integrator_diff(table, run.reference)
        out["integrator_comparison"] = {
            "integrator": run.sim.get("integrator"), "dt": run.sim.get("dt"), "rows": diff,
            "max_abs_rel_diff": {k: max((abs(d[f"{k}_rel_diff"]) for d in diff if d[f"{k}_rel_diff"] is not None),
                                        default=None) for k in INDEX_COLS},
        }
    if sens is not None and len(sens):
        srows = [dict(r, id=_id(r["variation"], r["actuator"], r["initial"])) for r in sens.to_dict("records")]
        judged, tables = {}, variation_tables(sens)
        for label, t in tables.items():
            judged[label] = findings(t, None, FINDINGS_JP)
        verdicts = [{"id": label, "variation": label, **{f["id"]: f["ours"]["holds"] for f in fs},
                     "return_over_draw": _return_over_draw(tables[label])}
                    for label, fs in judged.items()]
        out["sensitivity"] = {"rows": srows, "findings_by_variation": verdicts,
                              "note": "indices-only runs on the exact integrator (the default rows are the study's "
                                      "own runs); J_P here is J_P_net, and the findings are judged on |J_P_net| "
                                      "as in the findings table"}
    return to_jsonable(out)


def _return_over_draw(t: pd.DataFrame) -> list[dict[str, Any]]:
    """Each start at which 'planar truss most energy' fails (another actuator's |J_P_net| above the planar
    truss's), and whether it fails on a return weighed against a draw (``return_over_draw``: the larger one
    regenerates, J_P_net < 0, while the planar truss draws and has the largest signed J_P_net). A table
    without the planar truss or another actuator has none; several cases of one type count by their largest."""
    out = []
    for ini, grp in t.groupby("initial", sort=False):
        v = grp.groupby("actuator", sort=False)["J_P_net"].agg(lambda x: x.loc[x.abs().idxmax()]).dropna()
        if "planar_truss" not in v or len(v) < 2:
            continue
        top = v.abs().drop("planar_truss").idxmax()
        if abs(v[top]) <= abs(v["planar_truss"]):
            continue  # the planar truss is largest: no exception here
        out.append({"initial": ini, "actuator": top, "J_P_net": float(v[top]),
                    "planar_truss_J_P_net": float(v["planar_truss"]),
                    "return_over_draw": bool(v[top] < 0 < v["planar_truss"] and v.idxmax() == "planar_truss")})
    return out


def as_built_record(run: StudyRun) -> dict[str, Any]:
    """``results.json``'s ``as_built``: the 1 % damping cells (:attr:`StudyRun.as_built`), their
    settings, and where the hardware effects' rows are (``flexdamp study --realism``)."""
    from .realism import AS_BUILT_INITIALS, DAMPING

    rows = [dict(r, id=_id(r["actuator"], r["controller"], r["initial"]))
            for r in run.as_built.to_dict(orient="records")]
    return {"effect": "structural damping", "damping_ratio": DAMPING, "setting": f"beam.damping_ratio = {DAMPING:g} "
            "on every beam mode", "integrator": "exact", "controller": run.primary,
            "initials": list(AS_BUILT_INITIALS), "rows": rows, "skipped": run.as_built_skipped,
            "change": "(damped - idealised) / |idealised| (the idealised run is the table's exact run)",
            "hardware_effects": "the current limit and the proof-mass end stops run on Radau only (the exact "
                                "engine does not model them): flexdamp study --realism"}


# ---- rendering ----------------------------------------------------------------------------------------------------

def _f(v: Any, digits: int = 3) -> str:
    return "-" if v is None else fmt(v, digits)


def _yes(h: Any) -> str:
    return {True: "holds", False: "fails", None: "-"}.get(h, str(h))


#: The sections ``flexdamp study`` runs only when asked, said where they are not in the report (their
#: contents and durations as the options' help words them: a test keeps them equal).
OPT_IN_SENTENCE = (
    "Opt-in sections, not run by default: `flexdamp study --realism` (the actuators as built: structural damping, "
    "a current limit, end stops, a slew rate and the motor inductance; Radau runs: tens of minutes) and "
    "`flexdamp study --practical` (the second table: the four actuators under LQR, LQG, collocated and digital "
    "control on a finer, damped truth model with the current limit, its findings, and the robustness to "
    "unmodelled modes; Radau runs: about 3 min on a loaded 2-core machine).")


def render_blocks(res: dict[str, Any], figures: list[tuple[str, str]], run_time: float | None) -> list[tuple]:
    """The report as blocks: ``("h", level, text)``, ``("p", text)``, ``("table", header, rows)``, ``("img", caption, file)``."""
    B: list[tuple] = []
    sc = res["scenario"]
    B.append(("h", 1, f"flexdamp study: {sc['name']}"))
    B.append(("p", compared_sentence(res)))
    B.append(("h", 2, "Verdicts"))
    also = res["jp_column_beside_table1"]
    drawn = any(f.get("ours_drawn") for f in res["findings"])
    B.append(("table", ["finding (Sec. 7.1)", f"our numbers ({jp_label(res.get('findings_jp', 'J_P_net_mag'))} or J_D)",
                        f"ours on {also}"] + (["ours on J_P_drawn"] if drawn else [])
              + ["the study's Table 1", "agree?"],
              [[f["claim"], *verdict_cells(f, also, drawn)] for f in res["findings"]]))
    B.append(("p", f"Findings on energy are judged on {jp_label(res.get('findings_jp', 'J_P_net_mag'))} "
                   f"(ours) and J_P (Table 1); J_P beside Table 1 below is {also}. " + variant_sentence(res)
                   + regeneration_sentence(res) + sensitivity_sentence(res)))
    fitted = fitted_sentence(res)
    if fitted:
        B.append(("p", fitted))
    key = _key_numbers(res)
    if key:
        e0 = {r["E0"] for r in res["table"] if r["controller"] == res["primary_controller"] and r["initial"] == "all"}
        # E0 beside the numbers: J_P_net = J_R - E0 for a loop that brings the structure to rest
        start = f": E0 = {_f(e0.pop())} J" if len(e0) == 1 else ""
        B.append(("h", 2, f"Key numbers (LQR, all modes initially excited{start})"))
        B.append(("table", ["actuator", "J_D ours (J s)", "J_D Table 1 (J s)", "J_P_net (J)", "J_R (J)", "J_P_drawn (J)",
                            "J_P_abs (J)", "J_P Table 1 (J)", "saturated time (s)", "peak current (A)"], key))
    B.append(("p", "**The indices.** J = 1/2 int (x'Qx + V'RV) dt, the LQR cost (no single unit: the study's "
                   "Q = 1e4 I and R = I weigh metres, radians, their rates and volts as plain numbers); J_D = int E dt (J s), E the mechanical energy; the electrical energy "
                   "J_P (J) three ways: J_P_net = int sum_k V_k i_k dt (negative where the motors regenerate, "
                   "returning energy to the supply), J_P_drawn = sum_k int max(V_k i_k, 0) dt (each motor's drawn power only), J_P_abs = "
                   "int sum_k |V_k i_k| dt. Table 1's J_P is set beside J_P_abs: its entries are all positive and "
                   "sized like it."))
    assumed = [p for p in sc["parameters"] if p.get("source") == "assumed" and not p["parameter"].startswith("simulation.")]
    B.append(("box", "What was assumed (the study's values were lost)",
              [f"{p['parameter']} = {p['value']} {p['unit'] or ''}".rstrip() for p in assumed]
              + ["notes and the other parameters: 'Parameters and provenance' below"] if assumed else ["nothing: every constant is the study's or derived"]))
    sim = res["simulation"]
    B.append(("p", f"Integrator: {sim.get('integrator')}" + (f", dt = {sim['dt']} s" if sim.get("dt") else "")
                   + f"; runs stop below {sim.get('energy_tol')} of E(0) or at t_max = {sim.get('t_max')} s "
                   "(J, J_P_net and J_D then get their exact remainder to t = inf; J_P_abs and J_P_drawn take "
                   "the remainder's net value on one side, by its sign); "
                   f"the figures' time series cover {min(sim.get('t_record'), sim.get('t_max'))} s, sampled every "
                   f"{1e3 * sim.get('series_dt', 1e-3):g} ms by runs of their own: the energy, tip and coordinate "
                   "lines drawn between the samples differ from a ten times finer sampling by less than 1 % of each "
                   "curve's peak (tested); the voltages switch faster than that (the voltage figure's shading, "
                   "from the exact switch times, does not depend on the sampling). The "
                   f"indices come from separate runs, recorded every {sim.get('out_dt')} s, and depend on neither "
                   "sampling. Saturated time: the time any motor is at its voltage limit."
                   + (f" Run time: {run_time:.1f} s (wall clock on this machine of the runs, before the figures and "
                      "this report are made: the whole process takes longer; not in results.json)."
                      if run_time is not None else "")))
    if "practical" not in res:
        B.append(("p", OPT_IN_SENTENCE))
    B.append(("toc",))

    B.append(("h", 2, "Findings of Sec. 7.1"))
    th = res["thresholds"]
    B.append(("p", f"Each claim is tested on the {res['primary_controller']} rows of the table below and on the study's Table 1; thresholds: "
                   f"'much better' = a factor of at least {th['far_better_factor']}, 'very similar' = a ratio of at most "
                   f"{th['similar_ratio']}."))
    for f in res["findings"]:
        B.append(("p", f["paragraph"]))
    caveat = rigid_caveat(res)
    if caveat:
        B.append(("p", caveat))

    B.append(("h", 2, "Table 1 regenerated, beside the study's"))
    hdr = ["actuator", "initial", "J", "J T1", "J ratio", "J_P_abs (J)", "J_P T1 (J)", "J_P_abs ratio", "J_D (J s)",
           "J_D T1 (J s)", "J_D ratio"]
    rows = [[display_name(r["actuator"]), r["initial"], _f(r["J"]), _f(r["J_table1"]), _f(r["J_ratio"], 2),
             _f(r["J_P_abs"]), _f(r["J_P_table1"]), _f(r["J_P_abs_ratio"], 2), _f(r["J_D"]), _f(r["J_D_table1"]),
             _f(r["J_D_ratio"], 2)] for r in res["table"] if r["controller"] == res["primary_controller"]]
    B.append(("table", hdr, rows))
    B.append(("p", "T1 = the study's Table 1; ratio = ours / T1. Every run (both controllers) with the other indices "
                   "and diagnostics is in the appendix."))
    hdr = ["actuator", "controller", "initial", "J", "J_P_net (J)", "J_P_drawn (J)", "J_P_abs (J)", "J_D (J s)",
           "peak voltage (V)", "peak current (A)", "saturated time (s)", "t to 1 % E0 (s)", "energy audit",
           "ended by"]
    rows = [[display_name(r["actuator"]), r["controller"], r["initial"], _f(r["J"]), _f(r["J_P_net"]),
             _f(r["J_P_drawn"]), _f(r["J_P_abs"]), _f(r["J_D"]), _f(r["peak_voltage"]), _f(r.get("peak_current")),
             _f(r["saturated_time"]),
             _f(r["time_to_1pct"]), _f(r["energy_audit"], 2), r["ended_by"]] for r in res["table"]]
    all_runs = ("table", hdr, rows)
    if res["energy_lqr_vs_lqr"]:
        B.append(("h", 3, "What the energy LQR (Sec. 7.2) buys over the diagonal LQR"))
        B.append(("p", f"J_vs_lqr: {COLUMNS['J_vs_lqr'][1]}; J_P_abs_vs_lqr and J_D_vs_lqr the same for J_P_abs "
                       "and J_D." + _slow_beside(res)))
        B.append(("table", ["actuator", "initial", "J_vs_lqr", "J_P_abs_vs_lqr", "J_D_vs_lqr"],
                  [[display_name(r["actuator"]), r["initial"], _f(r["J_vs_lqr"]), _f(r["J_P_abs_vs_lqr"]),
                    _f(r["J_D_vs_lqr"])] for r in res["energy_lqr_vs_lqr"]]))

    B.append(("h", 2, "Damping ratio of each beam mode, open and closed loop"))
    modes = sorted({d["mode"] for d in res["damping"]})
    B.append(("table", ["actuator", "loop"] + [f"zeta mode {m}" for m in modes], _damping_rows(res["damping"], modes)))
    B.append(("p", _damping_caption(res["damping"]) + _neutral_sentence(res.get("open_loop_zero_eigenvalues") or {})))

    if res.get("as_built"):
        from .realism import as_built_blocks

        B += as_built_blocks(res["as_built"], display_name)

    ic = res.get("integrator_comparison")
    if ic:
        B.append(("h", 2, f"Integrator: {ic['integrator']} against exact"))
        mx = ic["max_abs_rel_diff"]
        B.append(("p", f"Relative difference of each index, ({ic['integrator']} (dt = {ic['dt']} s) - exact) / |exact|. "
                       "Largest magnitude: " + ", ".join(f"{k} {_f(v)}" for k, v in mx.items()) + "."))
        B.append(("table", ["actuator", "controller", "initial"] + [f"{k} diff" for k in INDEX_COLS],
                  [[display_name(r["actuator"]), r["controller"], r["initial"]]
                   + [_f(r[f"{k}_rel_diff"]) for k in INDEX_COLS] for r in ic["rows"]]))

    sens = res.get("sensitivity")
    if sens:
        B.append(("h", 2, "Sensitivity to the assumed constants"))
        B.append(("p", f"{varied_sentence(res)} The findings are judged again on "
                       f"the same definitions. {sensitivity_sentence(res)} {moves_sentence(res)}{return_sentence(res)}Note: "
                       f"{sens['note']}. The change of "
                       "every index in every run ((value - default) / |default|: for J_P_net, negative where less "
                       "is drawn or more returned) is in the appendix and in sensitivity.csv."))
        keys = [f["id"] for f in res["findings"]]
        B.append(("table", ["variation"] + [short_name(k) for k in keys],
                  [[v["variation"]] + [_yes(v[k]) for k in keys] for v in sens["findings_by_variation"]]))
        sens_rows = ("table", ["variation", "actuator", "initial", "J", "J change", "J_P_net (J)", "J_P_net change",
                               "J_D (J s)", "J_D change", "saturated (s)"],
                     [[r["variation"], display_name(r["actuator"]), r["initial"], _f(r["J"]),
                       _f(r["J_change"]), _f(r["J_P_net"]), _f(r["J_P_net_change"]), _f(r["J_D"]),
                       _f(r["J_D_change"]), _f(r.get("saturated_time"))] for r in sens["rows"]])
    else:
        sens_rows = None

    B.append(("h", 2, "Figures"))
    for cap, file in figures:
        B.append(("img", cap, file))

    B.append(("h", 2, "Appendix A: every run"))
    B.append(all_runs)
    if sens_rows is not None:
        B.append(("h", 2, "Appendix B: sensitivity, every run"))
        B.append(sens_rows)
    B.append(("h", 2, "Solver diagnostics"))
    d = res["diagnostics"]
    B.append(("p", f"Largest relative Riccati residual: {_f(d['riccati_residual_max'])}; largest |energy audit| "
                   f"(E0 - E + J_P_net - J_R) / E0: {_f(d['energy_audit_max_abs'])}."))
    B.append(("table", ["plant, controller", "Riccati residual"],
              [[k.replace("|", ", "), _f(v)] for k, v in d["riccati_residual"].items()]))

    B.append(("h", 2, "Parameters and provenance"))
    B.append(("table", ["parameter", "value", "unit", "source", "note"],
              [[p["parameter"], p["value"], p["unit"], p["source"], p["note"]] for p in sc["parameters"]]))
    B.append(("h", 2, "Terms used"))
    B.append(("table", ["term", "meaning"], [list(t) for t in GLOSSARY]))
    B.append(("h", 2, "Software"))
    B.append(("p", ", ".join(f"{k} {v}" for k, v in res["software"].items())))
    return B


def frequency_record(result, primary: str) -> dict[str, Any]:
    """``results.json``'s ``frequency_response``: what was measured and each mode's peaks
    (:func:`~flexdamp.study.frequency.mode_peaks`, :data:`~flexdamp.study.frequency.PEAK_COLUMNS`)
    of a :class:`~flexdamp.study.frequency.FrequencyResult`; the curves are in frequency.csv."""
    from .frequency import largest_response, raised_bands

    spec = result.spec
    peaks = result.peaks if result.peaks is not None else pd.DataFrame()
    rows = [dict(r, id=_id(r["actuator"], r["controller"], f"mode{int(r['mode'])}"))
            for r in peaks.to_dict(orient="records")]
    unit = rows[0]["unit"] if rows else (result.table["unit"].iloc[0] if len(result.table) else "")
    return {"disturbance": spec.describe(), "response": spec.response, "unit": unit, "f_min_hz": spec.f_min,
            "f_max_hz": spec.f_max, "controller": primary, "open_loop": "V = 0 (motors shorted)",
            "closed_loop": "V = -K x, unsaturated",
            "peak": "largest magnitude in the mode's band (geometric means with the neighbouring open-loop "
                    "natural frequencies), refined between grid points",
            "peak_reduction_dB": "20 log10(open_peak / closed_peak): positive, the loop lowers the peak",
            "closed_largest": {k: dict(zip(("dB", "Hz"), largest_response(result.table, k) or (None, None)))
                               for k in dict.fromkeys(result.table["actuator"])},
            "raised_bands_hz": {k: raised_bands(result.table, k, RAISED_DB)
                                for k in dict.fromkeys(result.table["actuator"])},
            "raised_bands": f"[low, high] Hz: where the closed loop is more than {RAISED_DB:g} dB above the open "
                            "loop (more compliant), bands narrower than a factor 1.2 left out",
            "peaks": rows}


def mode_numbering(record: dict[str, Any], damping: list[dict[str, Any]], primary: str) -> str:
    """Where the frequency response's open-loop mode numbers differ from the damping table's (locked-actuator)
    ones: which is which, matched by the open-loop natural frequency (within 1 %); ``""`` where they agree."""
    parts = []
    for kind in dict.fromkeys(r["actuator"] for r in record["peaks"]):
        labels = [d for d in damping if d["actuator"] == kind and d["controller"] == primary and d.get("f_open_hz")]
        pairs = []
        for r in (r for r in record["peaks"] if r["actuator"] == kind):
            f = r["natural_frequency_hz"]
            match = next((d for d in labels if d["zeta_open"] < 1.0 and abs(d["f_open_hz"] / f - 1) <= 0.01), None)
            pairs.append((r["mode"], f, match["mode"] if match else None))
        if any(m != k for k, _, m in pairs):
            parts.append(f"{display_name(kind)}: " + ", ".join(
                f"open-loop mode {k} ({_f(f, 4)} Hz) = " + (f"the damping table's mode {m}" if m else "no mode of the damping table")
                for k, f, m in pairs))
    return ("Mode numbers here and in the damping table (labelled by the locked-actuator modes) differ for "
            + "; ".join(parts) + ".") if parts else ""


#: What a free beam's frequency response leaves out (the report and ``flexdamp frequency`` say it alike).
FREE_BEAM_RESPONSE = ("On a free beam the response is the deflated plant's (its zero-momentum coordinates, as the "
                      "controller sees it): the rigid-body motion a load gives the whole beam is left out, so the "
                      "curves show its deformation only.")


def frequency_blocks(record: dict[str, Any], figure: tuple[str, str] | None,
                     csv: str | None, damping: list[dict[str, Any]] | None = None,
                     free: bool = False) -> tuple[list[tuple], list[tuple]]:
    """The report's section on the frequency response and its appendix (the peak table):
    ``results.json``'s ``frequency_response`` (``record``), its figure's caption and file and the CSV
    of the curves (both ``None`` without figures)."""
    where = (f"Every curve's numbers are in {csv}; " if csv else "") + ("`flexdamp frequency` draws the same for "
                                                                       "any load, node, response and controller.")
    out = [("h", 2, "Frequency response, open and closed loop"),
           ("p", (f"Tip displacement per unit {record['disturbance']} ({record['unit']}): the open loop (V = 0: each "
                  "motor shorted, so only its back-emf damps; the proof masses and wheels then ring almost as if "
                  "locked, and the root truss is a mechanism held by dampers, its compliance growing toward low "
                  "frequency) beside the closed loop of each actuator system (V = -K x with the study's gain, "
                  "unsaturated: the small-signal picture of the saturated loop). "
                  + ("The dotted lines are the open loop's natural frequencies. " if figure else "") + where
                  + (" " + FREE_BEAM_RESPONSE if free else "")))]
    appendix: list[tuple] = []
    if record["peaks"]:
        out.append(("p", _peaks_text(record) + " Every mode's peaks: Appendix C."))
        appendix.append(("h", 2, "Appendix C: frequency-response peaks"))
        words = CONTROLLER_WORDS.get(record["controller"], record["controller"])
        appendix.append(("p", f"Each mode's peak, open and closed loop ({words}): the largest magnitude in "
                         "the mode's band, from the geometric mean with the open-loop natural frequency below to "
                         f"that with the one above, within {record['f_min_hz']:g}-{record['f_max_hz']:g} Hz; dB re "
                         f"1 {record['unit']}; reduction = 20 log10(open / closed), positive where the loop lowers "
                         "the peak. An asterisk: the largest value is at a band edge (no peak inside the band: the "
                         "mode damped flat or moved out of it, as the root truss moves its modes). Modes here are "
                         "numbered by the open loop's natural frequencies in range; the damping table numbers the "
                         "locked-actuator modes, which differ for the root truss (its open loop is a mechanism held by "
                         "dampers)."))
        numbering = mode_numbering(record, damping or [], record["controller"])
        if numbering:
            appendix.append(("p", numbering))
        star = lambda r, k: "*" if r[f"{k}_peak_at_edge"] else ""  # noqa: E731
        appendix.append(("table", ["actuator", "open-loop mode", "f_n open (Hz)", "open peak (dB)", "at (Hz)", "closed peak (dB)",
                              "at (Hz)", "reduction (dB)"],
                    [[display_name(r["actuator"]), r["mode"], _f(r["natural_frequency_hz"], 4),
                      _f(r["open_peak_dB"], 4) + star(r, "open"), _f(r["open_peak_hz"], 4),
                      _f(r["closed_peak_dB"], 4) + star(r, "closed"), _f(r["closed_peak_hz"], 4),
                      _f(r["peak_reduction_dB"], 3)] for r in record["peaks"]]))
    if figure:
        out.append(("img", *figure))
    return out, appendix


def _slowest_real(res: dict[str, Any], controller: str) -> dict[str, float]:
    """Per actuator, the longest time constant (s, above 1 s) of a real closed-loop pole under ``controller``."""
    slow: dict[str, float] = {}
    for d in res["damping"]:
        tau = d.get("time_constant_closed_s")
        if d["controller"] == controller and tau is not None and tau > 1.0:  # slower than a second
            slow[d["actuator"]] = max(tau, slow.get(d["actuator"], 0.0))
    return slow


def _slow_beside(res: dict[str, Any]) -> str:
    """For the energy-LQR table: where its slow real poles are slower than LQR's (J_D does not see them)."""
    e, base = _slowest_real(res, "energy_lqr"), _slowest_real(res, res["primary_controller"])
    worse = [k for k, t in e.items() if t > base.get(k, 0.0)]
    if not worse:
        return ""
    return (" A J_D_vs_lqr below 1 does not see slow real poles (What J_D does not see, above): under energy LQR "
            + "; ".join(f"the {display_name(k)}'s slowest has a time constant of {_f(e[k])} s"
                        + (f" (LQR: {_f(base[k])} s)" if k in base else "") for k in worse) + ".")


def rigid_caveat(res: dict[str, Any]) -> str:
    """What J_D does not see: where an actuator system's closed loop has slow real poles (the root truss, a
    mechanism, lets the beam rotate rigidly, which holds no energy), their time constants (``""``: none)."""
    pc = res["primary_controller"]
    slow = _slowest_real(res, pc)
    if not slow:
        return ""
    which = "; ".join(f"the {display_name(k)}'s slowest, {_f(t)} s" for k, t in slow.items())
    return ("**What J_D does not see.** J_D integrates the mechanical energy; a rigid motion holds none. Where a "
            "system's closed loop has slow real (non-oscillating) poles, the structure can sit displaced with "
            f"little energy and J_D does not count it: under {CONTROLLER_WORDS.get(pc, pc)}, real poles with time "
            f"constants above 1 s ({which}; the damping table). "
            + ("The root truss is a mechanism: the beam rotates on it rigidly, and Fig. 13's tip takes seconds to "
               "come back while the energy is already below 1 % of E0. " if "planar_truss" in slow else "")
            + "The damping findings hold on J_D; a settling or excursion index would judge that motion.")


def compared_sentence(res: dict[str, Any]) -> str:
    """The report's opening: what this run compared (its actuator systems, controllers, beam and starts)."""
    sc = res["scenario"]
    kinds = list(dict.fromkeys(r["actuator"] for r in res["table"]))
    ctrls = list(dict.fromkeys(r["controller"] for r in res["table"]))
    starts = list(dict.fromkeys(r["initial"] for r in res["table"]))
    boundary = next((p["value"] for p in sc["parameters"] if p["parameter"] == "beam.boundary"), "clamped")
    beam = "free-floating" if boundary == "free" else "cantilevered"
    words = lambda xs: " and ".join(xs) if len(xs) < 3 else ", ".join(xs[:-1]) + " and " + xs[-1]  # noqa: E731
    n = {1: "one", 2: "two", 3: "three", 4: "four", 5: "five", 6: "six"}
    what = sc["description"][:1].upper() + sc["description"][1:]
    return (f"**What was compared.** {what}. "
            + (f"Each of the {n.get(len(kinds), len(kinds))} actuator systems" if len(kinds) > 1 else "The actuator system")
            + f" ({words([display_name(k) for k in kinds])}) is driven by the same DC motor under full-state "
            + words([CONTROLLER_WORDS.get(c, c) for c in ctrls]) + f" with voltage saturation and damps the {beam} "
            f"truss-beam from {n.get(len(starts), len(starts))} initial condition{'s' if len(starts) > 1 else ''} "
            f"({', '.join(starts)}); our numbers are set beside Clark's Table 1"
            + (" (a cantilever's: beside a free-floating beam a reference, not a target)" if beam == "free-floating"
               else "") + ", and his findings of Sec. 7.1 tested on both.")


def _damping_rows(damping: list[dict[str, Any]], modes: list[int]) -> list[list[str]]:
    """Per actuator: the open loop (motors shorted, the same under every controller), then each closed loop."""
    groups: dict[str, dict[str, dict[int, str]]] = {}

    def cell(zeta: Any, bending: Any) -> str:  # a label that hardly bends the beam says so (see the caption)
        return _f(zeta) + (" (rigid)" if is_rigid(bending) else "")

    for d in damping:
        loops = groups.setdefault(d["actuator"], {"open loop (V = 0)": {}})
        loops["open loop (V = 0)"][d["mode"]] = cell(d["zeta_open"], d.get("bending_ratio_open"))
        loops.setdefault(d["controller"], {})[d["mode"]] = cell(d["zeta_closed"], d.get("bending_ratio"))
    return [[display_name(k), loop] + [z.get(m, _f(None)) for m in modes] for k, loops in groups.items()
            for loop, z in loops.items()]


def _neutral_sentence(zero: dict[str, int]) -> str:
    """The open loops' zero eigenvalues: with the motors shorted nothing holds the actuators' own positions."""
    zero = {k: n for k, n in zero.items() if n}
    if not zero:
        return ""
    return (" With the motors shorted (V = 0) the open loop is only neutrally stable: "
            + ", ".join(f"{display_name(k)} {n} zero eigenvalue{'s' if n != 1 else ''}" for k, n in zero.items())
            + " (the actuators' own positions, a proof mass's travel, a wheel's angle, a link's extension, which "
              "only the loop holds).")


def _damping_caption(damping: list[dict[str, Any]]) -> str:
    """What the damping table shows, and every real closed-loop eigenvalue it shows as zeta = 1, with its time constant."""
    real, seen = [], set()
    for d in damping:
        for loop, k in (("open loop", "open"), (d["controller"], "closed")):
            tau = d.get(f"time_constant_{k}_s")
            if tau is not None and (d["actuator"], loop, d["mode"]) not in seen:
                seen.add((d["actuator"], loop, d["mode"]))
                real.append((d["actuator"], loop, d["mode"], d[f"f_{k}_hz"], tau))
    text = ("Eigenvalues of the unsaturated loop (closed: A - B K; open: V = 0, each motor shorted, so only its "
            "back-emf damps), each labelled by the locked beam mode it resembles most (damping.csv of `flexdamp "
            "simulate` gives the frequencies and the label's fit). A real eigenvalue shows as zeta = 1: it does not "
            "oscillate, and it can be slow")
    if real:
        text += ": " + "; ".join(
            f"{display_name(k)} ({loop}) mode {m}: real, |lambda|/2pi = {_f(f)} Hz, time constant {_f(tau)} s"
            for k, loop, m, f, tau in real)
    text += "."
    rigid, fast, seen = [], [], set()
    for d in damping:
        for loop, k in (("open loop", "bending_ratio_open"), (d["controller"], "bending_ratio")):
            r = d.get(k)
            if r is None or r != r or (d["actuator"], loop, d["mode"]) in seen:
                continue
            seen.add((d["actuator"], loop, d["mode"]))
            said = f"{display_name(d['actuator'])} ({loop}) mode {d['mode']} (bending ratio {r:.2g})"
            if is_rigid(r):
                rigid.append(said)
            elif r > FAST_BENDING:
                fast.append(said)
    if fast:
        text += (f" Labels far above their mode (bending ratio above {FAST_BENDING:g}, about the square of the "
                 "eigenvalue's frequency over the mode's): " + "; ".join(fast) + ": a much faster motion that carries "
                 "the mode's shape, not the mode.")
    if rigid:
        text += (" Labels that are a resemblance of shape, not a bending mode (bending ratio below "
                 f"{RIGID_BENDING:g}: the eigenvector stores less than that share of the strain energy its mode would "
                 "at the same deflection): " + "; ".join(rigid)
                 + ": a motion of positions the stiffness does not hold (a truss plate carrying the beam above it "
                   "rigidly), which looks like that mode's shape but hardly bends the beam; its zeta and time "
                   "constant are the hold on that motion, and the mode's bending decays through other eigenvalues.")
    return text


def _peaks_text(record: dict[str, Any]) -> str:
    """The frequency section's summary: each system's highest closed-loop peak (what is left to ring; the systems
    compare on it), the reductions (which also measure how lightly the open loop rings), where the loop raises
    the response, and where it softens the structure at low frequency."""
    best: dict[str, dict[str, Any]] = {}
    raised: dict[str, list[str]] = {}
    for r in record["peaks"]:
        k, red = r["actuator"], r["peak_reduction_dB"]
        if red is not None and red > best.get(k, {"peak_reduction_dB": -np.inf})["peak_reduction_dB"]:
            best[k] = r
        if red is not None and red < -RAISED_DB:  # beyond a rounding of the grid; at a band edge: a flank, said so
            raised.setdefault(k, []).append(f"{r['mode']}{_edge(r)}")
    top = {k: v for k, v in (record.get("closed_largest") or {}).items() if v.get("dB") is not None}
    lo, hi = record["f_min_hz"], record["f_max_hz"]
    at = lambda f: (" (largest at the lowest frequency drawn)" if f <= lo * (1 + 1e-9)  # noqa: E731
                    else " (largest at the highest frequency drawn)" if f >= hi * (1 - 1e-9) else "")
    text = (f"Largest closed-loop magnitude of each system over {lo:g}-{hi:g} Hz, lowest first (what is left to "
            f"respond, dB re 1 {record['unit']}; the systems compare on it): " + "; ".join(
                f"{display_name(k)} {_f(v['dB'], 3)} dB at {_f(v['Hz'], 3)} Hz{at(v['Hz'])}"
                for k, v in sorted(top.items(), key=lambda kv: kv[1]["dB"])) + ". " if top else "")
    text += ("Largest peak reduction, "
            "20 log10(open / closed), which also measures how lightly the shorted open loop rings: " + "; ".join(
                f"{display_name(k)} {_f(r['peak_reduction_dB'], 3)} dB{_edge(r)} at open-loop mode {r['mode']} "
                f"({_f(r['natural_frequency_hz'], 4)} Hz)" for k, r in best.items()) + " (* at a band edge: no peak "
            "inside).")
    if raised:
        text += (f" The loop raises the response by more than {RAISED_DB:g} dB at: " + "; ".join(
            f"{display_name(k)} mode{'s' if len(m) > 1 else ''} {', '.join(m)}" for k, m in raised.items())
            + " (* a band edge: the flank of a neighbouring or moved mode, not a peak).")
    soft = {k: b for k, b in (record.get("raised_bands_hz") or {}).items() if b}
    if soft:
        text += (f" The closed loop is more compliant than the open loop (by more than {RAISED_DB:g} dB) over: "
                 + "; ".join(f"{display_name(k)} " + ", ".join(f"{_f(lo, 3)}-{_f(hi, 3)} Hz" for lo, hi in b)
                             for k, b in soft.items())
                 + ": there the loop softens the structure.")
    return text


def _edge(r: dict[str, Any]) -> str:
    return "*" if r["open_peak_at_edge"] or r["closed_peak_at_edge"] else ""


def _agree(a: Any, b: Any) -> str:
    if a is None or b is None:
        return "-"
    return "yes" if a == b else "no"


def agreement(f: dict[str, Any], beside: str | None = None) -> str:
    """Whether ours and Table 1 agree on a finding. Where the J_P readings give different answers, it says
    so first and leads with ``beside`` (the variant set beside Table 1's J_P: the like-for-like reading)."""
    study = (f["study"] or {}).get("holds")
    main = _agree(f["ours"]["holds"], study)
    other = [o for o in map(f.get, SECOND_READINGS) if o and _agree(o["holds"], study) != main]
    if not other:
        return main
    other.sort(key=lambda o: o["jp"] != beside)
    named = [o["jp"] + (" (beside Table 1)" if o["jp"] == beside else "") for o in other]
    return (f"depends on J_P: {_agree(other[0]['holds'], study)} on " + " and ".join(named)
            + f", {main} on {jp_label(FINDINGS_JP)}")


def _differing(f: dict[str, Any]) -> list[dict[str, Any]]:
    """A finding's second J_P readings whose verdict on our numbers is not the main one's."""
    return [o for o in map(f.get, SECOND_READINGS) if o and o["holds"] != f["ours"]["holds"]]


def ours_verdict(f: dict[str, Any]) -> str:
    """Our verdict on a finding as every output words it: ``holds``/``fails``, on which J_P where the
    readings differ, and beside a verdict read off J_D alone how many damping ratios rise too."""
    return _yes(f["ours"]["holds"]) + (f" on {jp_label(FINDINGS_JP)}" if _differing(f) else "") + _zeta_note(f)


def verdict_cells(f: dict[str, Any], beside: str, drawn: bool = True) -> list[str]:
    """A verdicts-table row after its claim, as the report and the terminal show it: ours, ours on ``beside``
    (and on J_P_drawn), the study's Table 1, and whether they agree."""
    return ([ours_verdict(f), _reading(f, "ours_also")] + ([_reading(f, "ours_drawn")] if drawn else [])
            + [_yes((f["study"] or {}).get("holds")), agreement(f, beside)])


#: The report's terms of art, in one place (the report's last section but one).
GLOSSARY = (
    ("J, J_P_net, J_P_drawn, J_P_abs, J_D", "the indices: see 'The indices' at the top"),
    ("J_R (copper loss)", "int sum_k R_a i_k^2 dt (J): the motors' resistive heating; J_P_net = J_R - (what the "
                          "structure lost) for an undamped beam"),
    ("J_S (structural dissipation)", "int q'^T C q' dt (J), q' the coordinates' rates: what a damped structure dissipates itself (as built)"),
    ("regenerate", "a motor returning electrical energy to its supply (power V i < 0), as a brake does"),
    ("exact engine", "the default integrator: between switches of the voltage limit the loop is linear and is "
                     "propagated by matrix exponentials, the switches located to round-off, the indices "
                     "integrated in closed form, and the remainder to t = inf added from Lyapunov equations"),
    ("exact tail / remainder", "the indices from the end of a run to t = inf, added where the loop provably can "
                               "no longer saturate"),
    ("unsaturated loop", "V = -K x without the voltage limit: the linear closed loop the indices-only runs and "
                         "the damping ratios refer to"),
    ("energy LQR (energy_lqr)", "the LQR of Sec. 7.2: it minimises int ((1 - w) E + w sum_k R_a i_k^2) dt, "
                                "mechanical energy and copper loss (w = control.energy_weight; a small "
                                "control.stroke_weight keeps the actuators' own coordinates in view). By the energy "
                                "balance, w = 0.5 is Eq. 7.2's T + V + P: the supply power V i itself is indefinite "
                                "(a motor can return energy) and cannot be an LQR weight"),
    ("locked modes", "the structure's modes with every actuator held (motors locked): the labels of the "
                     "damping table"),
    ("participation", "the share of a closed-loop eigenvector's beam deflection in the locked mode it is "
                      "labelled by (mass-weighted; 1 = that mode alone)"),
    ("bending ratio", "an eigenvector's strain energy over what its labelled locked mode would store at the same "
                      "(mass-weighted) beam deflection: about 1 for a bending mode (somewhat above where actuator "
                      "masses ride on the beam: the deflection is weighed by the bare beam's mass), near 0 for a "
                      "rigid motion that only resembles the mode's shape"),
    ("Gram matrix", "G with index = x0' G x0 for the unsaturated loop (a Lyapunov solution per index): what makes "
                    "the 'all' entry a sum over the modes and their correlations"),
    ("band, band edge", "a mode's band in the frequency response runs between the geometric means with its "
                        "neighbouring open-loop natural frequencies; a largest value at its edge is a neighbour's "
                        "flank, not a peak"),
    ("velocity-authority bound", "a lower bound on J_D of an inertial actuator: its motor cannot move the part "
                                 "faster than its no-load speed at V_max, which limits how fast it can take energy "
                                 "out of a mode (study.bounds); the pointwise bound is 2/pi of the cycle-averaged one"),
)


def _zeta_note(f: dict[str, Any]) -> str:
    """Beside a verdict read off J_D alone (higher modes better): for how many actuators the damping ratio rises too."""
    n = f["ours"]["numbers"]
    if not n.get("zeta_judged"):
        return ""
    rigid = n.get("zeta_rigid")
    return (f" on J_D; zeta rises for {n['zeta_rising']} of {n['zeta_judged']}"
            + (f" ({rigid} not judged: a rigid label)" if rigid else ""))


def _reading(f: dict[str, Any], key: str) -> str:
    """A verdict cell of a second J_P reading (``ours_also``, ``ours_drawn``): the findings on J_D have none."""
    return _yes(f[key]["holds"]) if f.get(key) else "(J_D only)"


def regeneration_sentence(res: dict[str, Any]) -> str:
    """Which actuators return more electrical energy than they draw (J_P_net < 0) from every start under the
    primary controller, which draw, and what that does to a magnitude reading (``""`` when none returns)."""
    pc = res["primary_controller"]
    rows = [r for r in res["table"] if r["controller"] == pc and r.get("J_P_net") is not None]
    kinds = list(dict.fromkeys(r["actuator"] for r in rows))
    back = [k for k in kinds if all(r["J_P_net"] < 0 for r in rows if r["actuator"] == k)]
    if not back:
        return ""
    drive = [k for k in kinds if all(r["J_P_net"] > 0 for r in rows if r["actuator"] == k)]
    names = lambda ks: ", ".join(display_name(k) for k in ks)  # noqa: E731
    one = len(back) == 1
    text = (f"Under {CONTROLLER_WORDS.get(pc, pc)} the {names(back)} regenerate{'s' if one else ''}: J_P_net < 0 from "
            f"every start ({'its motors brake' if one else 'their motors brake'} the beam and return most of its "
            "energy, less the copper loss J_R, to the supply)")
    if not drive:
        return text + ". "
    return (text + f", while the {names(drive)} draw{'s' if len(drive) == 1 else ''} energy; a magnitude |J_P_net| "
            "weighs a return against a draw, so the energy findings are also judged on J_P_drawn, the energy "
            "supplies that take nothing back must deliver. ")


def short_name(finding_id: str) -> str:
    """A finding's name in a sentence: its id in words (``inertial_similar_energy`` -> inertial similar energy)."""
    return finding_id.replace("_", " ")


def variant_sentence(res: dict[str, Any]) -> str:
    """One generated sentence: the findings on energy whose verdict on our numbers changes with the J_P
    variant (``""`` when none does)."""
    flips = [f for f in res["findings"] if f.get("ours_also") and f["ours_also"]["holds"] != f["ours"]["holds"]]
    if not flips:
        return ""
    names = ", ".join(f"'{short_name(f['id'])}' would {'hold' if f['ours_also']['holds'] else 'fail'}"
                      for f in flips)
    return f"On {flips[0]['ours_also']['jp']} instead, {names}: that verdict depends on the J_P variant. "


def varied_sentence(res: dict[str, Any]) -> str:
    """Which assumed constants the sensitivity moved (one at a time) and which it left at their values."""
    from .calib_constants import PARAMS
    from .sensitivity import LINK_INERTIAS, LINK_INERTIAS_PARAMETER as LINKS

    PLAUSIBLE = {".".join(p.paths[0]): (p.lo, p.hi, p.unit) for p in PARAMS.values() if len(p.paths) == 1}

    rows = (res.get("sensitivity") or {}).get("rows") or []
    moved = {r["parameter"] for r in rows} - {"(default)"}
    assumed = [p["parameter"] for p in res["scenario"]["parameters"]
               if p.get("source") == "assumed" and not p["parameter"].startswith("simulation.")]

    def is_moved(name: str) -> bool:
        return name in moved or (name.rsplit(".", 1)[-1] in LINK_INERTIAS and LINKS in moved)

    nodes = sorted(m for m in moved if m.startswith("study.cases.") and m.endswith(".nodes"))
    labels: dict[str, list[str]] = {}
    for r in rows:
        labels.setdefault(r["parameter"], [])
        if r["variation"] not in labels[r["parameter"]]:
            labels[r["parameter"]].append(r["variation"])

    def values(name: str) -> str:  # the values tried, beside the plausible range where parameters.md gives one
        rng = PLAUSIBLE.get(name)
        return (f" ({', '.join(labels.get(name, []))}" + (f"; calibration range {rng[0]:g}-{rng[1]:g} {rng[2]}" if rng else "")
                + ")")

    named = [m + values(m) for m in sorted(moved) if m not in nodes and m != LINKS]
    named += [f"the truss links' inertias{values(LINKS)}"] if LINKS in moved else []
    if nodes:  # one variation moves every such type's units to the same other nodes (one assumed placement)
        kinds = [m.split(".")[2].replace("_", " ") for m in nodes]
        named.append(f"the {' and '.join(kinds)} units' nodes (together: the same other nodes for each)")
    left = [a for a in assumed if not is_moved(a)]
    weights = [a for a in left if a in ("control.energy_weight", "control.stroke_weight")]
    if weights and {r["controller"] for r in rows} == {"lqr"}:  # the energy LQR's weights: not in these runs
        left = [a for a in left if a not in weights]
    text = ("The assumed constants moved one at a time, each to the values named (parameters.md's ranges for the "
            "calibration, given beside, are wider: a flip further out is not excluded): " + "; ".join(named) + ".")
    if left:
        text += " Left at their values: " + ", ".join(left) + "."
    return text


#: Smallest rise (dB) of a mode's peak that the report calls raised by the loop (a peak at a band
#: edge is a neighbour's flank, not the mode's peak, and is never called raised).
RAISED_DB = 0.5


def _flipping(res: dict[str, Any]) -> list[tuple[dict[str, Any], list[str]]]:
    """Each sensitivity variation that flips one of our findings, with the ids it flips (against the default
    variation's verdicts, or the findings' own where the record has no default row)."""
    verdicts = (res.get("sensitivity") or {}).get("findings_by_variation") or []
    base = next((v for v in verdicts if v["variation"] == "default"), None)
    if base is None:
        base = {f["id"]: f["ours"]["holds"] for f in res["findings"]}
    keys = [f["id"] for f in res["findings"]]
    out = []
    for v in verdicts:
        changed = [k for k in keys if v.get(k) != base.get(k)]
        if v["variation"] != "default" and changed:
            out.append((v, changed))
    return out


def sensitivity_sentence(res: dict[str, Any]) -> str:
    """One generated sentence: which variations of the assumed constants flip which of our findings.

    The README quotes it (a test keeps the two the same)."""
    sens = res.get("sensitivity") or {}
    verdicts = sens.get("findings_by_variation") or []
    if not verdicts:
        return "No sensitivity runs."
    def named(v: dict[str, Any], key: str) -> str:
        # a flip of 'planar truss most energy' that only a return weighed against a draw makes: said
        weighed = key == "planar_truss_most_energy" and any(r.get("return_over_draw") for r in
                                                            v.get("return_over_draw") or [])
        return short_name(key) + (" on |J_P_net|: a return weighed against a draw" if weighed else "")

    flips = [f"{v['variation']} flips {len(changed)} ({', '.join(named(v, k) for k in changed)})"
             for v, changed in _flipping(res)]
    n = sum(v["variation"] != "default" for v in verdicts)
    if not flips:
        return f"None of the {n} variations of the assumed constants flips a finding."
    return f"Of the {n} variations of the assumed constants, only " + "; ".join(flips) + "."


def moves_sentence(res: dict[str, Any]) -> str:
    """For each variation that flips a finding, its largest J_D move over all its runs (not necessarily the
    flipped finding's cells) and whether the voltage limit takes part in it (the run's and the default's
    saturated time): a move of runs that never saturate is the LQR design's on the changed plant, not the
    limit's (``""`` when no variation flips one; no claim where a saturated time is missing)."""
    rows = (res.get("sensitivity") or {}).get("rows") or []
    default = {(r["actuator"], r["initial"]): r for r in rows if r["variation"] == "default"}
    parts = []
    for v, _ in _flipping(res):
        mine = [r for r in rows if r["variation"] == v["variation"] and r.get("J_D_change") is not None
                and (r["actuator"], r["initial"]) in default]
        if not mine or "saturated_time" not in mine[0]:
            continue
        r = max(mine, key=lambda r: abs(r["J_D_change"]))
        d = default[(r["actuator"], r["initial"])]
        sat = (r.get("saturated_time"), d.get("saturated_time"))
        if any(x is None or x != x for x in sat):
            continue  # no saturated time: no claim about the limit
        still = sat[0] == 0 and sat[1] == 0
        parts.append(f"under {v['variation']}, the {display_name(r['actuator'])}'s {r['initial']} J_D, "
                     f"{100 * r['J_D_change']:+.0f} % (saturated {_f(r['saturated_time'])} s, at the default "
                     f"{_f(d['saturated_time'])} s: " + ("neither run reaches the voltage limit, so the move is the "
                                                          "LQR design's on the changed plant" if still else
                                                          "the voltage limit takes part") + ")")
    if not parts:
        return ""
    return "Where each variation that flips a finding moves J_D most: " + "; ".join(parts) + ". "


def return_sentence(res: dict[str, Any]) -> str:
    """The sensitivity variations under which 'planar truss most energy' fails on a return weighed against a
    draw (|J_P_net| of a regenerating actuator above the planar truss's draw), and how many of that variation's
    exceptions they are (``""`` when none is)."""
    parts = []
    for v in (res.get("sensitivity") or {}).get("findings_by_variation") or []:
        rows = v.get("return_over_draw") or []
        back = [r for r in rows if r.get("return_over_draw", True)]
        if not back:
            continue
        which = "; ".join(f"{r['initial']}: the {display_name(r['actuator'])} returns {_f(-r['J_P_net'])} J (J_P_net "
                          f"{_f(r['J_P_net'])} J), the planar truss's J_P_net is {_f(r['planar_truss_J_P_net'])} J"
                          for r in back)
        share = "its only exception" if len(rows) == 1 else (f"all {len(rows)} of its exceptions" if len(back) == len(rows)
                                                             else f"{len(back)} of its {len(rows)} exceptions")
        parts.append(f"{v['variation']} ({share}; {which})")
    if not parts:
        return ""
    return ("'Planar truss most energy' fails on a return weighed against a draw under " + "; ".join(parts)
            + ": there the signed J_P_net ranks the planar truss first. The sensitivity runs do not split the "
            "power into drawn and returned (that would triple their cost), so J_P_drawn is not judged here. ")


def fitted_sentence(res: dict[str, Any]) -> str | None:
    """On a scenario with constants fitted to Table 1 (provenance ``fitted``, e.g. ``study-fitted``):
    which of Sec. 7.1's findings hold under that set, from this study's own verdicts; ``None``
    when nothing is fitted (the default scenario)."""
    fitted = [p for p in res["scenario"]["parameters"] if p.get("source") == "fitted"]
    if not fitted:
        return None
    fs = res["findings"]
    hold = [f["id"] for f in fs if f["ours"]["holds"]]
    fail = [f["id"] for f in fs if f["ours"]["holds"] is False]
    agree = sum(1 for f in fs if f["ours"]["holds"] is not None and f["ours"]["holds"] == (f["study"] or {}).get("holds"))
    consts = ", ".join(f"{p['parameter']} = {p['value']} {p['unit'] or ''}".rstrip() for p in fitted)
    return (f"**Under the constants fitted to Table 1** ({consts}; provenance fitted, consistent with Table 1, "
            f"not recovered constants), {len(hold)} of {len(fs)} findings hold on our numbers"
            + (f" ({', '.join(hold)})" if hold else "") + (f" and {len(fail)} fail ({', '.join(fail)})" if fail else "")
            + f"; ours agree with Table 1's own verdict on {agree} of {len(fs)}.")


def verdict_sentence(res: dict[str, Any]) -> str:
    """One generated sentence: each finding's verdict on our numbers (worded as the report's verdicts
    table, :func:`ours_verdict`) and on the study's Table 1 (the README quotes it)."""
    parts = []
    for f in res["findings"]:
        study = (f["study"] or {}).get("holds")
        alts = [f"on {o['jp']}: {_yes(o['holds'])}" for o in _differing(f)]
        alt = f" ({'; '.join(alts)})" if alts else ""
        parts.append(f"{short_name(f['id'])}: ours {ours_verdict(f)}{alt}, Table 1 {_yes(study)}")
    return "Findings of Sec. 7.1 on the default scenario: " + "; ".join(parts) + "."


def _key_numbers(res: dict[str, Any]) -> list[list[str]]:
    rows = []
    for r in res["table"]:
        if r["controller"] != res["primary_controller"] or r["initial"] != "all":
            continue
        rows.append([display_name(r["actuator"]), _f(r["J_D"]), _f(r["J_D_table1"]), _f(r["J_P_net"]), _f(r["J_R"]),
                     _f(r["J_P_drawn"]),
                     _f(r["J_P_abs"]), _f(r["J_P_table1"]), _f(r["saturated_time"]), _f(r.get("peak_current"))])
    return rows


def _slug(text: str) -> str:
    """A heading's anchor as Markdown renderers make it (Python-Markdown's ``toc``, GitHub's): punctuation
    dropped, spaces to hyphens (``Findings of Sec. 7.1`` -> ``findings-of-sec-71``), so report.md's contents
    links work wherever it is read, and report.html's ids are the same."""
    return re.sub(r"[-\s]+", "-", re.sub(r"[^\w\s-]", "", text).strip().lower())


def _md_cell(s: Any) -> str:
    return str(s).replace("|", "\\|").replace("\n", " ")


def to_markdown(blocks: list[tuple]) -> str:
    out = []
    for b in blocks:
        if b[0] == "h":
            out.append("#" * b[1] + " " + b[2])
        elif b[0] == "p":
            out.append(b[1])
        elif b[0] == "table":
            out.append("| " + " | ".join(map(_md_cell, b[1])) + " |")
            out.append("|" + "---|" * len(b[1]))
            out += ["| " + " | ".join(map(_md_cell, r)) + " |" for r in b[2]]
        elif b[0] == "img":
            out.append(f"![{b[1]}]({b[2]})\n\n*{b[1]}*")
        elif b[0] == "box":
            out.append(f"> **{b[1]}**\n>")
            out += [f"> - {line}" for line in b[2]]
        elif b[0] == "toc":
            out.append("**Contents:** " + " · ".join(f"[{h[2]}](#{_slug(h[2])})" for h in blocks
                                                       if h[0] == "h" and h[1] == 2 and h[2] != "Verdicts"
                                                       and not h[2].startswith("Key numbers")))
        out.append("")
    return "\n".join(out)


_CSS = ("body{font-family:sans-serif;max-width:1200px;margin:1em auto;padding:0 1em;line-height:1.35}"
        ".box{border:2px solid #3a6ea5;background:#f2f7fc;padding:0.3em 1em;margin:0.8em 0;font-size:0.9em}"
        ".box ul{margin:0.3em 0;columns:3}.toc{font-size:0.9em}td:first-child{text-align:left}"
        "table{border-collapse:collapse;margin:1em 0;font-size:0.85em}td,th{border:1px solid #bbb;padding:2px 6px}"
        "th{background:#eee}td{text-align:right}img{max-width:100%}figure{margin:1.5em 0}")


def to_html(blocks: list[tuple], folder: Path) -> str:
    """Self-contained HTML: figures embedded as base64 PNG."""
    out = ["<!DOCTYPE html><html><head><meta charset='utf-8'><title>flexdamp study</title>",
           f"<style>{_CSS}</style></head><body>"]
    inline = lambda s: re.sub(r"`([^`]+)`", r"<code>\1</code>",  # noqa: E731  (the Markdown's emphasis and code)
                              re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", html.escape(str(s))))
    for b in blocks:
        if b[0] == "h":
            out.append(f"<h{b[1]} id='{_slug(b[2])}'>{html.escape(b[2])}</h{b[1]}>")
        elif b[0] == "p":
            out.append(f"<p>{inline(b[1])}</p>")
        elif b[0] == "box":
            out.append(f"<div class='box'><strong>{html.escape(b[1])}</strong><ul>"
                       + "".join(f"<li>{html.escape(line)}</li>" for line in b[2]) + "</ul></div>")
        elif b[0] == "toc":
            out.append("<p class='toc'><strong>Contents:</strong> " + " &middot; ".join(
                f"<a href='#{_slug(h[2])}'>{html.escape(h[2])}</a>" for h in blocks
                if h[0] == "h" and h[1] == 2 and h[2] != "Verdicts" and not h[2].startswith("Key numbers")) + "</p>")
        elif b[0] == "table":
            out.append("<table><tr>" + "".join(f"<th>{html.escape(str(h))}</th>" for h in b[1]) + "</tr>")
            out += ["<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in r) + "</tr>" for r in b[2]]
            out.append("</table>")
        elif b[0] == "img":
            data = base64.b64encode((folder / b[2]).read_bytes()).decode("ascii")
            out.append(f"<figure><img alt='{html.escape(b[1])}' src='data:image/png;base64,{data}'>"
                       f"<figcaption>{html.escape(b[1])}</figcaption></figure>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"


def write_outputs(out: Path, run: StudyRun, sens: pd.DataFrame | None, run_time: float | None,
                  figures: bool = True, calibration: dict[str, Any] | None = None, jobs: int = 1,
                  realism: pd.DataFrame | None = None, practical: dict[str, Any] | None = None,
                  practical_table: pd.DataFrame | None = None,
                  progress: Callable[[str, int, int | None], None] | None = None) -> dict[str, Path]:
    """Write ``table1.csv``, ``results.json``, the figures, ``report.md`` and ``report.html`` into ``out``;
    ``progress(description, done, total)`` after each (the figures one by one).

    ``realism`` (:func:`flexdamp.study.realism.realism_table`, ``flexdamp study --realism``) adds
    ``realism.csv``, its rows under ``results.json``'s ``realism`` and its report section; ``practical``
    (:func:`flexdamp.study.practical.practical_results`, ``flexdamp study --practical``) its tree under
    ``results.json``'s ``practical``, ``practical.csv`` (``practical_table``) and its report section.

    Each file is written atomically (:func:`flexdamp.outputs.atomic_path`), the tables and
    ``results.json`` first, so a failure later (a figure, a full disk) keeps them; the names
    written go to ``.flexdamp-files`` for :func:`remove_stale`. The figures are drawn on up
    to ``jobs`` local processes.
    """
    out.mkdir(parents=True, exist_ok=True)
    files: dict[str, Path] = {}
    tick = Ticker(progress, 2)  # results.json and the report; the figures add theirs once planned
    res = build_results(run, sens)
    if calibration is not None:  # the shipped record by default (flexdamp study), none with --calibration none
        res["calibration"] = to_jsonable({k: calibration[k] for k in ("provenance", "main", "reading_switches",
                                                                      "unreproducible", "consistency", "bounds")
                                          if k in calibration})
    csv = out / "table1.csv"
    with atomic_path(csv) as tmp:
        run.table.to_csv(tmp, index=False, float_format=f"%.{SIG}g", lineterminator="\n")
    files["table1.csv"] = csv
    tables = {"table1": run.table}
    if sens is not None and len(sens):
        with atomic_path(out / "sensitivity.csv") as tmp:
            sens.to_csv(tmp, index=False, float_format=f"%.{SIG}g", lineterminator="\n")
        files["sensitivity.csv"] = out / "sensitivity.csv"
        tables["sensitivity"] = sens
    for name, table in tables.items():  # the units and meanings a CSV header cannot carry
        files[f"{name}_columns.csv"] = write_columns(out / f"{name}.csv", columns_frame(table.columns))
    if realism is not None:  # only when asked for: the default results.json is unchanged
        res["realism"] = to_jsonable(realism.to_dict(orient="records"))
        with atomic_path(out / "realism.csv") as tmp:
            realism.to_csv(tmp, index=False, float_format=f"%.{SIG}g", lineterminator="\n")
        files["realism.csv"] = out / "realism.csv"
    if practical is not None:  # flexdamp study --practical: the second table (opt-in)
        res["practical"] = to_jsonable(practical)
        if practical_table is not None:
            with atomic_path(out / "practical.csv") as tmp:
                practical_table.to_csv(tmp, index=False, float_format=f"%.{SIG}g", lineterminator="\n")
            files["practical.csv"] = out / "practical.csv"
    from .frequency import study_frequency

    freq = study_frequency(run)  # linear algebra only: its peak table is in every results.json
    if len(freq.table):
        res["frequency_response"] = frequency_record(freq, run.primary)
    files["results.json"] = write_text(out / "results.json", dumps(res))
    tick("results.json")
    figs: list[tuple[str, str]] = []
    freq_fig = None
    if figures:
        from .figures import FREQUENCY_FIGURE, study_figures

        # the frequency figure drawn with the others (on the same processes), shown in its own section
        for cap, path in study_figures(out, run, sens, jobs=jobs, frequency=freq, progress=tick, after=1):
            files[path.name] = path
            if path.name == FREQUENCY_FIGURE:
                freq_fig = (cap, path.name)
            else:
                figs.append((cap, path.name))
    blocks = render_blocks(res, figs, run_time)
    if len(freq.table):  # the curves: their CSV (a table: written with or without the figure)
        with atomic_path(out / "frequency.csv") as tmp:
            freq.table.to_csv(tmp, index=False, float_format=f"%.{SIG}g", lineterminator="\n")
        files["frequency.csv"] = out / "frequency.csv"
        from .frequency import FREQUENCY_UNITS

        files["frequency_columns.csv"] = write_columns(out / "frequency.csv",  # as `flexdamp frequency` writes it
                                                       columns_frame(freq.table.columns, own=FREQUENCY_UNITS))
        # its own section, before the figure list
        body, appendix = frequency_blocks(res["frequency_response"], freq_fig, "frequency.csv",
                                          res["damping"], free=run.scenario.beam_params.boundary.value == "free")
        at = next((i for i, b in enumerate(blocks) if b[:3] == ("h", 2, "Figures")), len(blocks))
        blocks[at:at] = body
        at = next((i for i, b in enumerate(blocks) if b[:3] == ("h", 2, "Solver diagnostics")), len(blocks))
        blocks[at:at] = appendix
    if calibration is not None:
        from .calibration_record import report_blocks

        at = next((i for i, b in enumerate(blocks) if b[:3] == ("h", 2, "Solver diagnostics")), len(blocks))
        bp = run.scenario.beam_params
        blocks[at:at] = report_blocks(calibration, res["findings"], res.get("findings_jp"),
                                      beam=(bp.EI.value, bp.length.value, bp.mass_per_length.value))
    if realism is not None:
        from .realism import report_blocks as realism_blocks

        at = next((i for i, b in enumerate(blocks) if b[:3] == ("h", 2, "Figures")), len(blocks))
        blocks[at:at] = realism_blocks(realism)
    if practical is not None:
        from .practical import report_blocks as practical_blocks

        at = next((i for i, b in enumerate(blocks) if b[:3] == ("h", 2, "Figures")), len(blocks))
        blocks[at:at] = practical_blocks(res["practical"])
    files["report.md"] = write_text(out / "report.md", to_markdown(blocks))
    files["report.html"] = write_text(out / "report.html", to_html(blocks, out))
    tick("report")
    return files


#: The list of files the last study run wrote into its folder (one name a line).
MANIFEST = ".flexdamp-files"
_STUDY_FILES = re.compile(r"^(table1\.csv|sensitivity\.csv|frequency\.csv|realism\.csv|practical\.csv|results\.json|report\.(md|html)|"
                          r"fig\d+\w*\.png|(damping|indices|sensitivity|frequency)\.png)$")


def remove_stale(out: Path, files: dict[str, Path]) -> tuple[list[str], list[str]]:
    """Remove the files an earlier study run wrote into ``out`` that this run did not write.

    The earlier run's files are those of its ``.flexdamp-files``; study-like files not in
    it (a folder written by an older flexdamp, before the list existed) are only listed.
    Returns ``(removed, listed)`` names; writes this run's list.
    """
    out = Path(out)
    names = {Path(p).name for p in files.values()}
    manifest = out / MANIFEST
    earlier: set[str] = set()
    if manifest.is_file():
        earlier = {n for n in manifest.read_text(encoding="utf-8").splitlines() if n and "/" not in n}
    removed = []
    for name in sorted(earlier - names):
        f = out / name
        if f.is_file():
            f.unlink()
            removed.append(name)
    listed = sorted(f.name for f in out.iterdir()
                    if f.is_file() and f.name not in names and f.name not in earlier and _STUDY_FILES.match(f.name))
    write_text(manifest, "".join(n + "\n" for n in sorted(names)))
    return removed, listed
