"""The calibration record ``flexdamp study`` reads: the one shipped with flexdamp
(``flexdamp/data/calibration.json``, written by ``flexdamp calibrate``; its command line, flexdamp
version and date inside) or another, and the report section it makes. Light on purpose: the
default study only reads this JSON (no fit, no SciPy)."""

from __future__ import annotations

import json
import math
from importlib import resources
from typing import Any

from .tables import _display as _words  # an actuator in the report's words
from .calib_readings import Reading


__all__ = ["SHIPPED_NAME", "shipped_calibration", "read_calibration", "report_blocks"]

#: The shipped record, in ``flexdamp/data``; regenerate with its ``provenance.command``
#: (``tests/study/test_calibrate.py::test_shipped_calibration_record_is_reproduced`` does).
SHIPPED_NAME = "calibration.json"


def read_calibration(text: str, source: str) -> dict[str, Any]:
    """A calibration record from JSON ``text``; ``source`` says where it came from (for the report).
    Raises ``ValueError`` (or ``KeyError``/``TypeError``) when it is not a calibration record."""
    rec = json.loads(text)
    rec["main"], rec["consistency"]  # noqa: B018 - a calibration record
    rec["source"] = source
    return rec


def shipped_calibration() -> dict[str, Any] | None:
    """The shipped record (``None`` when the installation lacks it)."""
    f = resources.files("flexdamp") / "data" / SHIPPED_NAME
    if not f.is_file():
        return None
    return read_calibration(f.read_text(encoding="utf-8"), "shipped")


def _provenance_sentence(rec: dict[str, Any]) -> str | None:
    prov = rec.get("provenance")
    src = rec.get("source")
    where = ("the calibration record shipped with flexdamp (flexdamp/data/calibration.json)" if src == "shipped"
             else f"the calibration record {src}" if src else "a calibration record")
    if not prov:
        return f"From {where} (no provenance recorded)."
    return (f"From {where}, written by `{prov['command']}` (flexdamp {prov['flexdamp_version']}, "
            f"{prov['created']})" + ("; `flexdamp study --calibration none` leaves this section out, "
                                     "`--calibration FILE` uses another record." if src == "shipped" else "."))


def _yes(h: Any) -> str:
    return {True: "holds", False: "fails", None: "-"}.get(h, str(h))


def findings_blocks(rec: dict[str, Any], ours: list[dict[str, Any]] | None = None,
                    ours_jp: str | None = None) -> list[tuple]:
    """Sec. 7.1's findings under the record's fitted set (its saturated runs) beside ``ours`` (the
    study's own verdicts, judged on ``ours_jp``) and Table 1; nothing when the record has none, and
    no ``ours`` column unless both are judged on the same J_P."""
    from .findings import jp_label

    fit = rec["main"].get("findings")
    if not fit:
        return []
    same = ours is not None and rec["main"].get("findings_jp") == ours_jp
    mine = {f["id"]: f["ours"]["holds"] for f in ours} if same else {}
    hdr = ["finding (Sec. 7.1)"] + (["ours, this study's constants"] if same else []) + ["ours, fitted set", "Table 1"]
    rows = [[f["claim"]] + ([_yes(mine.get(f["id"]))] if same else []) + [_yes(f["ours"]["holds"]),
                                                                          _yes((f["study"] or {}).get("holds"))]
            for f in fit]
    held = [f["claim"] for f in fit if f["ours"]["holds"]]
    text = (f"Under the fitted set (saturated runs), {len(held)} of {len(fit)} of Sec. 7.1's findings hold on our numbers"
            + (f" (energy judged on {jp_label(rec['main']['findings_jp'])})" if rec["main"].get("findings_jp") else
               " (energy judged on the reading's J_P)") + ".")
    if same:
        flips = [f["claim"] for f in fit if f["ours"]["holds"] != mine.get(f["id"])]
        text += (" Fitting the constants changes no verdict." if not flips else
                 " Fitting the constants flips: " + "; ".join(flips))
    return [("p", text), ("table", hdr, rows)]


def _anchor(name: str, fit: dict[str, Any], beam: tuple[float, float, float] | None) -> tuple[str, str] | None:
    """``(cell, outside)`` of a fitted constant against its default's anchor (:data:`.calib_constants.ANCHORS`):
    the table's cell and, when the fitted value leaves the anchor, the sentence's clause (else ``""``);
    ``None`` without an anchor. A frequency anchor needs ``beam`` (``EI``, length, mass per length of the
    scenario), and only serves when its mass per length is the record's default (the beam it was fitted on)."""
    from .calib_constants import ANCHORS

    a = ANCHORS.get(name)
    if a is None:
        return None
    held = None
    if a.frequency and beam is not None and math.isclose(beam[2], fit["default"], rel_tol=1e-9):
        held = beam[:2]
    if a.frequency and held is None:
        return None
    v, v0 = a.value(fit["value"], *(held or ())), a.value(fit["default"], *(held or ()))
    where = "inside" if a.lo <= v <= a.hi else "outside"
    shown = f"{a.quantity} {v:.3g} {a.unit}" + (f" (default {v0:.3g})" if a.frequency else "")
    cell = f"{shown}; anchor {a.lo:g}-{a.hi:g} {a.unit}: {where}"
    side = "above" if v > a.hi else "below"
    clause = (f"{name} = {fit['value']:.3g} {fit['unit']}"
              + (f" puts the {a.quantity} at {v:.3g} {a.unit} ({v0:.3g} at the default)" if a.frequency else "")
              + f", {side} the {a.lo:g}-{a.hi:g} {a.unit} of {a.source}")
    return cell, clause if where == "outside" else ""


def reading_row_label(r: dict[str, Any]) -> str:
    """A ``reading_switches`` row's label naming what its J_P was compared with (:meth:`.Reading.compared_label`;
    records written before it said 'J_P absolute' on unsaturated rows too)."""
    if "|sat|" in r.get("key", "") or "key" not in r:
        return r["reading"]
    return Reading.from_key(r["key"]).compared_label(False)


def report_blocks(rec: dict[str, Any], ours: list[dict[str, Any]] | None = None,
                  ours_jp: str | None = None, beam: tuple[float, float, float] | None = None) -> list[tuple]:
    """The report section "Why our numbers differ from Table 1" from a ``calibration.json`` record
    (blocks as :func:`flexdamp.study.report.render_blocks`); ``ours``, ``ours_jp``: the study's own
    findings, set beside the fitted set's (:func:`findings_blocks`); ``beam``: ``(EI, length,
    mass_per_length)`` of the study's scenario, for the fitted mass per length's first bending frequency."""
    m = rec["main"]
    fom = m["figure_of_merit"]
    B: list[tuple] = [("h", 2, "Why our numbers differ from Table 1")]
    B.append(("p", _provenance_sentence(rec)))
    sat = (fom.get("fitted_saturated") or {})
    B.append(("p", "Lost constants fitted to the study's own Table 1 (flexdamp calibrate; reading: "
                   f"{m['reading']['label']}). RMS of "
                   "log10(ours/Table 1) over the 48 numbers: default "
                   f"{fom['default']['overall']:.3f}, fitted {fom['fitted']['overall']:.3f} (unsaturated)"
                   + (f", {sat['fitted']['overall']:.3f} (saturated runs; default {sat['default']['overall']:.3f})"
                      if sat else "") + ". The unsaturated search compares Table 1's J_P with |J_P_net| under "
                   "either J_P reading (J_P_abs is not a quadratic form of the initial state, so it has no "
                   "unsaturated closed form): the readings table's unsaturated rows compare |J_P_net|, and only its rows "
                   "of saturated runs tell the two J_P readings apart. The fitted set is consistent with Table 1 "
                   "under that reading, "
                   "not a recovery of the study's constants" + (" (the fit is degenerate)." if
                                                                 m["identifiability"].get("degenerate") else ".")))
    anchors = {n: _anchor(n, f, beam) for n, f in m["fitted"].items()}
    B.append(("table", ["constant", "fitted", "default", "identified", "against its default's anchor"],
              [[n, f"{f['value']:.4g} {f['unit']}", f"{f['default']:.4g}",
                m["identifiability"].get("params", {}).get(n, {}).get("identified", "-"),
                anchors[n][0] if anchors[n] else "-"]
               for n, f in m["fitted"].items()]))
    outside = [a[1] for a in anchors.values() if a and a[1]]
    if outside:
        B.append(("p", "Outside the anchors their defaults were chosen from (parameters.md): " + "; ".join(outside)
                       + ". The fitted set agrees better with Table 1 through constants outside what the defaults "
                         "stand for, so the study runs on the defaults and the fit is a reading of Table 1, not a "
                         "correction of them."))
    B.append(("table", ["reading", "RMS"],
              [[reading_row_label(r), f"{(r.get('fom_unsaturated') if r.get('fom_unsaturated') == r.get('fom_unsaturated') and r.get('fom_unsaturated') is not None else r.get('fom_saturated')):.3f}"]
               for r in rec["reading_switches"]]))
    if rec["unreproducible"]:
        B.append(("table", ["cell", "best factor", "reason"],
                  [[f"{_words(u['actuator'])} {u['initial']} {u['index']}", f"{u['best_factor']:.2g}", u["reason"]]
                   for u in rec["unreproducible"]]))
    sup = rec["consistency"]["superposition"]
    B.append(("p", "Table 1's own superposition. Unsaturated, J, J_D and the copper loss J_R are quadratic forms of "
                   "the initial state, so the 'all' entry (eight modes at 20 J) follows from the single-mode entries "
                   "(100 J) and the correlations between modes. 'Implied by its modes 1-3': Table 1's modes 1-3 put "
                   "on the diagonal of our model's Gram matrix (its modes 4-8 and its correlations kept) and summed. "
                   "J_R is not in Table 1: it is implied by the energy balance, J_R = E0 - J_P for motors that "
                   "regenerate on our model, E0 + J_P for motors that draw (or where E0 - J_P would be negative). Ratio = Table 1 'all' / implied. 'Possible "
                   "at all': whether the 'all' entry lies in the range any correlations of modes with that diagonal "
                   "allow (triangle inequality); 'yes' leaves the cell unexplained, not confirmed."))
    B.append(("table", ["actuator", "index", "Table 1 'all'", "implied by its modes 1-3", "ratio", "possible at all"],
              [[_words(s["actuator"]), s["index"], f"{s['table_all']:.4g}", f"{s['implied_all']:.4g}", f"{s['ratio']:.3g}",
                "yes" if s["possible"] else "no"] for s in sup]))
    B += findings_blocks(rec, ours, ours_jp)
    bad = [t for t in rec["consistency"]["text_vs_table"] if t["holds_on_table1"] is False]
    if bad:
        B.append(("p", "Sec. 7.1 against Table 1 itself: " + "; ".join(f"{t['claim']} fails ({t['detail']})" for t in bad)))
    below = [b for b in rec["bounds"] if b["study_below_bound"]]
    cells = ", ".join(sorted({f"{_words(b['actuator'])} {b['initial']}" for b in rec["bounds"]}))
    if below:
        strict = [b for b in below if b.get("study_below_strict_bound")]
        B.append(("p", "Below the velocity-authority bound on J_D (cycle-averaged) at the fitted constants: "
                       + ", ".join(f"{_words(b['actuator'])} {b['initial']} ({b['J_D_study']:.4g} < {b['J_D_bound']:.4g} J s)"
                                   for b in below)
                       + (f"; below even the pointwise bound: {', '.join(_words(b['actuator']) + ' ' + b['initial'] for b in strict)}."
                          if strict else "; none below the pointwise bound (2/pi of it)." if "J_D_bound_strict" in below[0]
                          else ".")))
    elif rec["bounds"]:
        B.append(("p", f"Every inertial cell of Table 1 ({cells}) is above the velocity-authority bound on J_D "
                       "at the fitted constants."))
    return B
