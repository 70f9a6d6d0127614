"""The study's qualitative findings (Sec. 7.1), each a test computed from a results table.

Every finding is a function of a table with columns ``actuator, initial, J_D`` and a J_P
column named by its caller (ours: :data:`FINDINGS_JP`, and the energy findings once more on
:data:`~flexdamp.study.reference.TABLE1_JP_COLUMN`, the variant beside Table 1, and on
:data:`DRAWN_JP`, the energy drawn from the supply; the study's Table 1: ``J_P``). It returns a :class:`Finding`: whether the claim holds, the numbers it
was judged on, and one generated sentence. :func:`findings` runs all of them on our
table and on the study's Table 1, so the report can say, for each claim, whether our
numbers support it and whether the study's own table does.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
import pandas as pd

from ..actuators import display_name
from .reference import TABLE1_JP_COLUMN

__all__ = ["Finding", "FINDINGS", "JP_FINDINGS", "findings", "THRESHOLDS", "paragraph", "FINDINGS_JP", "DRAWN_JP", "SECOND_READINGS",
           "jp_label"]

#: The J_P variant our findings on energy are judged on, in the study table and in every
#: sensitivity variation alike: the magnitude of the net electrical energy ``|J_P_net|``.
#: It is exact to t = inf (Lyapunov remainder), so it does not depend on where a run stops,
#: and indices-only runs (the sensitivity's) give it; ``J_P_abs`` is not converged where the
#: energy decays slowly (the reaction wheel from mode 1 reaches the 600 s limit with 0.9 % of
#: E0 left: 167.6 J there, 168.1 J at 1171 s). Both readings fit Table 1's signs and sizes.
FINDINGS_JP = "J_P_net_mag"
#: The J_P variant of a supply that takes nothing back: the positive part of the electrical power,
#: integrated. ``|J_P_net|`` weighs what a regenerating motor returns (J_P_net < 0: the inertia-type
#: actuators) against what a driving one draws (the planar truss); this reading does not.
DRAWN_JP = "J_P_drawn"
#: The keys of a finding's second and third readings (on the J_P variant beside Table 1, and on DRAWN_JP).
SECOND_READINGS = ("ours_also", "ours_drawn")


def jp_label(jp: str) -> str:
    """How a J_P column is named in a sentence."""
    return {"J_P_net_mag": "|J_P_net|", "J_P": "J_P (Table 1)"}.get(jp, jp)

# the study's claims name its four actuators (Table 1's rows), so the findings do too
INERTIAL = ("proof_mass", "reaction_wheel")
TRUSS = ("planar_truss", "planar_truss_proof_mass")

#: Thresholds of the tests (stated in the report; part of results.json).
THRESHOLDS = {
    "far_better_factor": 5.0,   # "much better": J_D at least this many times smaller
    "similar_ratio": 1.5,       # "very similar": largest / smallest J_P at most this
}


@dataclass(frozen=True)
class Finding:
    """One claim judged on one table."""

    key: str
    claim: str
    test: str
    holds: bool | None  # None: the table lacks the rows to judge
    numbers: dict[str, Any] = field(default_factory=dict)
    text: str = ""



def _val(t: pd.DataFrame, kind: str, initial: str, col: str) -> float | None:
    # on the arrays: a boolean frame filter per value cost 8 ms, and the findings ask ~600 times
    hit = np.flatnonzero((t["actuator"].to_numpy() == kind) & (t["initial"].to_numpy() == initial))
    if not hit.size or pd.isna(v := t[col].to_numpy()[hit[0]]):
        return None
    return float(v)


def _rigid_modes(t: pd.DataFrame, kind: str) -> set[int]:
    """The modes whose closed-loop label is a rigid motion on ``kind``'s rows (``rigid_labels``, "1,2")."""
    if "rigid_labels" not in t:
        return set()
    hit = np.flatnonzero(t["actuator"].to_numpy() == kind)
    v = t["rigid_labels"].to_numpy()[hit[0]] if hit.size else ""
    return {int(m) for m in str(v).split(",") if m.strip().isdigit()} if isinstance(v, str) else set()


def _g(v: float) -> str:
    return f"{v:,.0f}" if abs(v) >= 1000 else f"{v:.3g}"


def _missing(key: str, claim: str, test: str) -> Finding:
    return Finding(key, claim, test, None, {}, "the table lacks the rows to judge this")


def truss_most_damping(t: pd.DataFrame, jp: str = "J_P") -> Finding:
    claim = "The truss actuators add the most damping (Figs. 11-14, Table 1)."
    test = "for the all-mode initial condition, both truss actuators have a smaller J_D than both inertial ones"
    v = {k: _val(t, k, "all", "J_D") for k in TRUSS + INERTIAL}
    if any(x is None for x in v.values()):
        return _missing("truss_most_damping", claim, test)
    worst_truss = max(v[k] for k in TRUSS)
    best_inertial = min(v[k] for k in INERTIAL)
    holds = worst_truss < best_inertial
    text = ("J_D (all modes): " + ", ".join(f"{display_name(k)} {_g(v[k])}" for k in TRUSS + INERTIAL) + " J s; "
            f"the larger truss value ({_g(worst_truss)}) is {'below' if holds else 'not below'} "
            f"the smaller inertial value ({_g(best_inertial)})")
    return Finding("truss_most_damping", claim, test, holds, {f"J_D.{k}.all": v[k] for k in v}, text)


def planar_truss_mode1(t: pd.DataFrame, jp: str = "J_P") -> Finding:
    f = THRESHOLDS["far_better_factor"]
    claim = "The planar truss is much better than the inertia-type actuators at damping mode 1."
    test = (f"J_D of the planar truss from mode 1 is at least {f:g} times smaller than that of every inertia-type "
            "actuator (proof mass, reaction wheel, planar truss proof mass)")
    others = INERTIAL + ("planar_truss_proof_mass",)
    pt = _val(t, "planar_truss", "mode1", "J_D")
    v = {k: _val(t, k, "mode1", "J_D") for k in others}
    if pt is None or any(x is None for x in v.values()):
        return _missing("planar_truss_mode1", claim, test)
    best = min(v.values())
    factor = best / pt if pt > 0 else float("inf")
    holds = factor >= f
    text = (f"J_D (mode 1): planar truss {_g(pt)} J s against " + ", ".join(f"{display_name(k)} {_g(v[k])}" for k in others)
            + f"; the best inertia-type value is {_g(factor)} times the planar truss's "
            f"({'at least' if holds else 'less than'} {f:g})")
    nums = {"J_D.planar_truss.mode1": pt, **{f"J_D.{k}.mode1": v[k] for k in others}, "factor": factor}
    return Finding("planar_truss_mode1", claim, test, holds, nums, text)


def inertial_similar_energy(t: pd.DataFrame, jp: str = "J_P") -> Finding:
    r = THRESHOLDS["similar_ratio"]
    claim = "The inertia-type actuators consume very similar energy for every initial condition."
    test = (f"for each initial condition, the larger {jp_label(jp)} of proof mass and reaction wheel is at most "
            f"{r:g} times the smaller (the planar truss proof mass, which Sec. 7.1 also calls inertia-type: "
            "the same test with it is stated beside, not judged)")
    initials = [i for i in dict.fromkeys(t["initial"])]
    nums, parts, holds, wide = {}, [], True, []
    for ini in initials:
        a, b = (_val(t, k, ini, jp) for k in INERTIAL)
        if a is None or b is None:
            continue
        ratio = _spread(a, b)
        nums[f"ratio.{ini}"] = ratio
        nums[f"{jp}.proof_mass.{ini}"], nums[f"{jp}.reaction_wheel.{ini}"] = a, b
        parts.append(f"{ini} {_g(a)} / {_g(b)} J (ratio {_g(ratio)})")
        holds = holds and ratio <= r
        c = _val(t, "planar_truss_proof_mass", ini, jp)
        if c is not None:
            wide.append((_spread(a, b, c), ini))
    if not parts:
        return _missing("inertial_similar_energy", claim, test)
    text = f"{jp_label(jp)} proof mass / reaction wheel: " + "; ".join(parts)
    if wide:
        worst, at = max(wide)
        nums["ratio_with_planar_truss_proof_mass"] = worst
        text += (f"; with the planar truss proof mass the largest ratio is {_g(worst)} ({at}): the claim would "
                 + ("hold" if worst <= r else "fail"))
    return Finding("inertial_similar_energy", claim, test, holds, nums, text)


def _spread(*values: float) -> float:
    """Largest over smallest magnitude (``inf`` when the smallest is 0)."""
    m = sorted(abs(v) for v in values)
    return m[-1] / m[0] if m[0] > 0 else float("inf")


def planar_truss_most_energy(t: pd.DataFrame, jp: str = "J_P") -> Finding:
    claim = "The planar truss consumes the most energy."
    test = f"for each initial condition, the planar truss has the largest {jp_label(jp)} of the four actuators"
    initials = [i for i in dict.fromkeys(t["initial"])]
    nums, parts, exceptions = {}, [], []
    for ini in initials:
        v = {k: _val(t, k, ini, jp) for k in TRUSS + INERTIAL}
        if any(x is None for x in v.values()):
            continue
        for k, x in v.items():
            nums[f"{jp}.{k}.{ini}"] = x
        top = max(v, key=lambda k: v[k])
        parts.append(f"{ini}: planar truss {_g(v['planar_truss'])} J, largest {display_name(top)} {_g(v[top])} J"
                     if top != "planar_truss" else f"{ini}: planar truss {_g(v['planar_truss'])} J (largest)")
        if top != "planar_truss":
            exceptions.append(ini)
    if not parts:
        return _missing("planar_truss_most_energy", claim, test)
    text = "; ".join(parts) + (f"; exceptions: {', '.join(exceptions)}" if exceptions else "")
    return Finding("planar_truss_most_energy", claim, test, not exceptions, nums, text)


def higher_modes_better(t: pd.DataFrame, jp: str = "J_P") -> Finding:
    """Judged as the study judged it, on J_D (Sec. 7.1 reads it off Table 1). J_D ~ E0 / (2 zeta omega)
    falls with a mode's frequency even at an equal damping ratio, so where the table has the
    closed-loop damping ratios (``zeta_1..3``, ours) the text gives them beside: whether the
    ratio itself rises is another question, stated, not judged."""
    claim = "Every actuator damps higher modes better than lower modes."
    test = "for every actuator, J_D decreases from mode 1 to mode 2 to mode 3 (equal initial energy; the study's reading)"
    nums, parts, fails, zetas = {}, [], [], []
    for k in INERTIAL + TRUSS:
        v = [_val(t, k, f"mode{i}", "J_D") for i in (1, 2, 3)]
        if any(x is None for x in v):
            continue
        for i, x in enumerate(v, 1):
            nums[f"J_D.{k}.mode{i}"] = x
        ok = v[0] > v[1] > v[2]
        parts.append(f"{display_name(k)} {' > '.join(_g(x) for x in v) if ok else ', '.join(_g(x) for x in v)} J s"
                     + ("" if ok else " (not decreasing)"))
        if not ok:
            fails.append(display_name(k))
        z = [_val(t, k, "mode1", f"zeta_{i}") if f"zeta_{i}" in t else None for i in (1, 2, 3)]
        rigid = _rigid_modes(t, k) & {1, 2, 3}
        if rigid and all(x is not None for x in z):  # a rigid motion's zeta says nothing of the mode's bending
            zetas.append(f"{display_name(k)} not judged (mode {', '.join(map(str, sorted(rigid)))}'s label is a rigid "
                         "motion, not its bending)")
            nums["zeta_rigid"] = nums.get("zeta_rigid", 0) + 1
        elif all(x is not None for x in z):
            for i, x in enumerate(z, 1):
                nums[f"zeta.{k}.mode{i}"] = x
            rising = z[0] < z[1] < z[2]
            nums["zeta_rising"] = nums.get("zeta_rising", 0) + int(rising)
            nums["zeta_judged"] = nums.get("zeta_judged", 0) + 1
            zetas.append(f"{display_name(k)} {', '.join(f'{x:.3g}' for x in z)}{' (rising)' if rising else ''}")
    if not parts:
        return _missing("higher_modes_better", claim, test)
    text = "J_D for modes 1, 2, 3: " + "; ".join(parts)
    if zetas:
        text += (". J_D ~ E0/(2 zeta omega) falls with frequency even at an equal damping ratio; the closed-loop "
                 "damping ratios of modes 1, 2, 3 (unsaturated loop): " + "; ".join(zetas))
    return Finding("higher_modes_better", claim, test, not fails, nums, text)


FINDINGS: tuple[Callable[..., Finding], ...] = (
    truss_most_damping, planar_truss_mode1, inertial_similar_energy, planar_truss_most_energy, higher_modes_better,
)
#: The findings judged on a J_P variant (the others on J_D only).
JP_FINDINGS = ("inertial_similar_energy", "planar_truss_most_energy")


def findings(ours: pd.DataFrame, study: pd.DataFrame | None, ours_jp: str = FINDINGS_JP,
             also_jp: str | None = TABLE1_JP_COLUMN) -> list[dict[str, Any]]:
    """Each finding judged on our table (``ours_jp`` as J_P) and on the study's Table 1.

    ``J_P_net_mag`` (:data:`FINDINGS_JP`) is made from ``J_P_net`` when the table lacks it. The
    findings on energy (:data:`JP_FINDINGS`) are judged on ours a second time on ``also_jp`` (the
    variant beside Table 1) when the table has it: ``ours_also`` (``None`` for the others), so a
    verdict that depends on the variant says so; and on :data:`DRAWN_JP`, the energy a supply must
    deliver: ``ours_drawn``.
    """
    if ours_jp == "J_P_net_mag" and ours_jp not in ours.columns and "J_P_net" in ours.columns:
        ours = ours.assign(J_P_net_mag=ours["J_P_net"].abs())
    def has(jp: str | None) -> bool:
        return jp is not None and jp != ours_jp and jp in ours.columns and bool(ours[jp].notna().any())

    def record(f: Finding | None, jp: str) -> dict[str, Any] | None:
        return None if f is None else {"jp": jp, "holds": f.holds, "numbers": f.numbers, "text": f.text}

    out = []
    for fn in FINDINGS:
        a = fn(ours, ours_jp)
        b = fn(study, "J_P") if study is not None else None
        energy = a.key in JP_FINDINGS
        c = fn(ours, also_jp) if energy and has(also_jp) else None
        d = fn(ours, DRAWN_JP) if energy and has(DRAWN_JP) and DRAWN_JP != also_jp else None
        out.append({"id": a.key, "claim": a.claim, "test": a.test,
                    "ours": {"holds": a.holds, "numbers": a.numbers, "text": a.text},
                    "ours_also": record(c, also_jp or ""), "ours_drawn": record(d, DRAWN_JP),
                    "study": None if b is None else {"holds": b.holds, "numbers": b.numbers, "text": b.text},
                    "paragraph": paragraph(a, b, c, also_jp or "", d)})
    return out


def _verdict(h: bool | None, plural: bool = False) -> str:
    if plural:
        return {True: "support", False: "do not support", None: "cannot judge"}[h]
    return {True: "supports", False: "does not support", None: "cannot judge"}[h]


def paragraph(ours: Finding, study: Finding | None, also: Finding | None = None, also_jp: str = "",
              drawn: Finding | None = None) -> str:
    """The generated paragraph of one finding (numbers formatted as in the tables); ``also``: ours
    judged on the J_P variant ``also_jp`` instead; ``drawn``: ours judged on the energy drawn from
    the supply (:data:`DRAWN_JP`)."""
    s = f"**{ours.claim}** Test: {ours.test}. Our numbers {_verdict(ours.holds, plural=True)} it: {ours.text}."
    if also is not None:
        s += (f" Judged on {jp_label(also_jp)} instead, our numbers {_verdict(also.holds, plural=True)} it"
              + (" too" if also.holds == ours.holds else " (the verdict depends on the J_P variant)")
              + f": {also.text}.")
    if drawn is not None:
        s += (f" On the energy a supply must deliver ({jp_label(DRAWN_JP)}: no credit for what regenerating "
              f"motors return), our numbers {_verdict(drawn.holds, plural=True)} it: {drawn.text}.")
    if study is not None:
        s += f" The study's Table 1 {_verdict(study.holds)} it: {study.text}."
        if ours.holds is not None and study.holds is not None:
            s += " Ours and the study's agree" if ours.holds == study.holds else " Ours and the study's disagree"
            other = [(f, jp) for f, jp in ((also, also_jp), (drawn, DRAWN_JP))
                     if f is not None and f.holds is not None and (f.holds == study.holds) != (ours.holds == study.holds)]
            if other:  # the readings on which the agreement turns (both turn the same way: it is yes or no)
                s += (f" ({'they agree' if other[0][0].holds == study.holds else 'they disagree'} on "
                      + " and ".join(jp_label(jp) for _, jp in other) + ")")
            s += "."
    return s
