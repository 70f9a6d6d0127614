"""Sensitivity of the indices (and the findings) to the constants the transcription lost.

parameters.md marks ``R_a``, ``V_max``, the beam's mass per length, the inertial
actuators' nodes and the truss links' inertias as "assumed". Each is moved over a
plausible range, one at a time, and the affected actuator systems are re-run.

The cheaper honest path: indices-only runs (``power_split=False``; exact ``J``,
``J_P`` net and ``J_D``, with the exact unsaturated remainder) on the exact
integrator; the default is the study's own runs (the same exact indices). ``EI`` stays fixed when the mass per length moves: the study's
20 J / 0.089 m relation fixes ``EI / L^3`` independently of the mass.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations
from pathlib import Path
from typing import Any, Callable, Iterable

import pandas as pd

from ..actuators import actuator_class
from .cases import case_nodes, prepare, relative_change, run_case
from .parallel import JobGroup, Ticker
from ..scenario import Scenario, load_scenario

__all__ = ["Variation", "default_variations", "run_sensitivity", "plan_sensitivity", "SensitivityPlan", "SENS_INDICES"]

SENS_INDICES = ("J", "J_P_net", "J_D")
#: The truss links' inertias (assumed in parameters.md), varied on every type that has them.
LINK_INERTIAS = ("link_pivot_inertia", "link_extension_inertia")
#: The ``parameter`` of the variations that scale every truss type's link inertias together.
LINK_INERTIAS_PARAMETER = "truss link inertias"


@dataclass(frozen=True)
class Variation:
    """One parameter moved to one value: ``overrides`` for :func:`load_scenario`, the actuators it affects."""

    parameter: str
    label: str
    overrides: dict[str, Any]
    actuators: tuple[str, ...] | None = None  # None: every actuator system


#: The most other placements a type's sensitivity runs all of; above, each unit moved to a neighbouring free node.
ALL_PLACEMENTS_UP_TO = 10


def _other_placements(default: tuple[int, ...], candidates: tuple[int, ...]) -> list[tuple[int, ...]]:
    """The placements of ``default``'s units besides it: all of them where there are at most
    :data:`ALL_PLACEMENTS_UP_TO` (the study's 4-element beam: 3), else those with one unit moved to a free
    neighbouring candidate node (a finer mesh: 8 elements would give 55, 20 elements 1,139)."""
    here = tuple(sorted(default))
    every = [alt for alt in combinations(candidates, len(here)) if alt != here]
    if len(every) <= ALL_PLACEMENTS_UP_TO:
        return every
    pos = {k: i for i, k in enumerate(candidates)}
    moved = set()
    for unit in here:
        for step in (-1, 1):
            i = pos.get(unit, -10) + step
            if 0 <= i < len(candidates) and candidates[i] not in here:
                moved.add(tuple(sorted(set(here) - {unit} | {candidates[i]})))
    return sorted(moved)


def default_variations(scenario: Scenario) -> list[Variation]:
    """The plausible ranges: R_a 1..5 Ohm, V_max 50..150 V, rho +-20 %, other nodes, link inertias x0.5..x2.

    A value the scenario already has is not a variation (``V_max = 50 V`` on a scenario at 50 V moves
    nothing). Other nodes: every other placement of a type's units where there are few, else each unit
    moved to a neighbouring node (:func:`_other_placements`)."""
    m = scenario.motor_params
    out = [Variation("motor.R_a", f"R_a = {v:g} Ohm", {"motor": {"R_a": v}}) for v in (1.0, 5.0) if v != m.R_a.value]
    out += [Variation("motor.V_max", f"V_max = {v:g} V", {"motor": {"V_max": v}}) for v in (50.0, 150.0)
            if v != m.V_max.value]
    rho = scenario.beam_params.mass_per_length.value
    for f in (0.8, 1.2):
        val = [f * r for r in rho] if isinstance(rho, list) else f * rho
        out.append(Variation("beam.mass_per_length", f"rho x{f:g}", {"beam": {"mass_per_length": val}}))
    n = scenario.beam_params.n_elements.value
    boundary = scenario.beam_params.boundary.value
    cases = [c.model_dump() for c in scenario.study.cases]
    # the nodes of the types placed at chosen nodes (the inertial actuators) are assumed
    for kind in dict.fromkeys(c["actuator"] for c in cases):
        cls = actuator_class(kind)
        idx = next((i for i, c in enumerate(cases) if c["actuator"] == kind and c["nodes"]), None)
        if idx is None or cls.node_rule() != "required":
            continue
        default = tuple(cases[idx]["nodes"])
        for alt in _other_placements(default, tuple(cls.candidate_nodes(n, boundary))):
            new = [dict(c) for c in cases]
            new[idx]["nodes"] = list(alt)
            out.append(Variation(f"study.cases.{kind}.nodes", f"nodes {','.join(map(str, alt))}",
                                 {"study": {"cases": new}}, (kind,)))
    linked = tuple(k for k, p in scenario.actuator_params.items() if any(name in p for name in LINK_INERTIAS))
    for f in (0.5, 2.0):
        ov = {kind: {name: f * scenario.actuator_params[kind][name].value
                     for name in LINK_INERTIAS if name in scenario.actuator_params[kind]} for kind in linked}
        out.append(Variation(LINK_INERTIAS_PARAMETER, f"link inertias x{f:g}", ov, linked))
    return out


DEFAULT = "default"


def run_sensitivity(
    path: str | Path | None,
    scenario: Scenario,
    baseline: pd.DataFrame | None = None,
    variations: Iterable[Variation] | None = None,
    initials: Iterable[str] | None = None,
    controller: str = "lqr",
    on_run: Callable[[str, int, int], None] | None = None,
    jobs: int = 1,
) -> pd.DataFrame:
    """One row per (variation, actuator, initial): the indices and their relative change from the default.

    Parameters
    ----------
    path : path or None
        The scenario file ``scenario`` was loaded from (variations overlay it).
    baseline : DataFrame, optional
        The study's own table (:attr:`~flexdamp.study.StudyRun.table`, exact integrator):
        its ``controller`` rows are the default (``J``, ``J_P_net``, ``J_D`` are exact to
        ``t = inf`` whichever way a run was stepped, so they are the same numbers an
        indices-only run gives, to rounding). Without it the default is run here.
    initials : iterable of str, optional
        Default the scenario's.
    jobs : int
        Local processes (:func:`~flexdamp.study.parallel.run_jobs`).
    """
    initials = _initials(scenario, initials)
    plan = plan_sensitivity(path, scenario, variations, initials, controller, on_run,
                            default_from_study=_baseline_rows(baseline, controller, initials, scenario) is not None)
    return plan.finish(plan.group.run(jobs), baseline)


@dataclass
class SensitivityPlan:
    """The sensitivity's runs before they run (:func:`plan_sensitivity`): its jobs, to run alone
    or beside the study's (:func:`.parallel.run_groups`), and ``finish(results, baseline)``, the table."""

    group: JobGroup
    finish: Callable[[list[Any], pd.DataFrame | None], pd.DataFrame]


def _initials(scenario: Scenario, initials: Iterable[str] | None) -> list[str]:
    return list(initials) if initials is not None else list(scenario.study.initials)


def plan_sensitivity(
    path: str | Path | None,
    scenario: Scenario,
    variations: Iterable[Variation] | None = None,
    initials: Iterable[str] | None = None,
    controller: str = "lqr",
    on_run: Callable[[str, int, int], None] | None = None,
    default_from_study: bool = True,
) -> SensitivityPlan:
    """The runs of :func:`run_sensitivity` (its parameters but ``baseline`` and ``jobs``).

    ``default_from_study``: the default rows come from the study's table, given to
    ``finish`` (a study that ran every case of ``scenario`` with ``controller`` and these
    initials has them); else the default is run here too. Every variation's scenario is
    loaded here: a bad one fails before any run.
    """
    variations = list(variations) if variations is not None else default_variations(scenario)
    initials = _initials(scenario, initials)
    variations = ([] if default_from_study else [Variation("(default)", DEFAULT, {})]) + \
        [v for v in variations if v.label != DEFAULT]
    plan = []
    for var in variations:
        sc = load_scenario(path, var.overrides)
        for case in sc.cases():
            if var.actuators is None or case.actuator in var.actuators:
                plan.append((var, sc, case))

    def job(var: Variation, sc: Scenario, case) -> Callable[[], list[dict[str, Any]]]:
        def go() -> list[dict[str, Any]]:
            prep = prepare(sc, case.actuator, case.nodes, controller=controller)
            out = []
            for ini in initials:
                res = run_case(sc, case.actuator, case_nodes(case, prep[0]), ini, prepared=prep, controller=controller,
                               power_split=False, method="exact")
                out.append({"parameter": var.parameter, "variation": var.label,
                            **{k: res.row[k] for k in ("actuator", "controller", "initial")},
                            "nodes": res.row["nodes"] or "-",  # as in table1.csv
                            **{k: res.row[k] for k in SENS_INDICES}, "saturated_time": res.row["saturated_time"],
                            "ended_by": res.row["ended_by"]})
            return out
        return go

    tick = Ticker(on_run, len(plan) * len(initials))

    def done(i: int, got: list[dict[str, Any]]) -> None:
        var, _, case = plan[i]
        tick(f"{var.label}: {case.actuator}", len(got))

    def finish(out: list[list[dict[str, Any]]], baseline: pd.DataFrame | None) -> pd.DataFrame:
        base_rows = _baseline_rows(baseline, controller, initials, scenario) if default_from_study else []
        if base_rows is None:
            raise ValueError("baseline: the study's table lacks a default case of the sensitivity "
                             f"({controller}, initials {', '.join(initials)})")
        rows = base_rows + [r for rows in out for r in rows]
        base = {(r["actuator"], r["initial"]): r for r in rows if r["variation"] == DEFAULT}
        for row in rows:
            for k in SENS_INDICES:
                row[f"{k}_change"] = relative_change(row[k], base.get((row["actuator"], row["initial"]), {}).get(k))
        # the leading columns of every results table (RESULT_COLUMNS), each index beside its change
        cols = ["parameter", "variation", "actuator", "nodes", "controller", "initial"]
        cols += [c for k in SENS_INDICES for c in (k, f"{k}_change")] + ["saturated_time", "ended_by"]
        return pd.DataFrame(rows)[cols] if rows else pd.DataFrame(columns=cols)

    vmax = scenario.motor_params.V_max.value
    costs = [_expected_cost(vmax, sc) for _, sc, _ in plan]
    return SensitivityPlan(JobGroup([job(*p) for p in plan], done, costs), finish)


def _expected_cost(vmax: float, sc: Scenario) -> float:
    """A job's expected time, for the order the jobs start in: a lower voltage limit saturates
    more (on the default study the V_max = 50 V jobs are the longest, 5-10x the others)."""
    v = sc.motor_params.V_max.value
    return (vmax / v) ** 2 if 0 < v < vmax else 1.0


def _baseline_rows(baseline: pd.DataFrame | None, controller: str, initials: list[str],
                   scenario: Scenario) -> list[dict[str, Any]] | None:
    """The default rows from the study's table, or ``None`` when it lacks any case (then it is run)."""
    if baseline is None or not len(baseline):
        return None
    t = baseline[baseline["controller"] == controller].set_index(["actuator", "initial"])
    rows = []
    for case in scenario.cases():
        for ini in initials:
            if (case.actuator, ini) not in t.index:
                return None
            r = t.loc[(case.actuator, ini)]
            rows.append({"parameter": "(default)", "variation": DEFAULT, "actuator": case.actuator, "nodes": r["nodes"],
                         "controller": controller, "initial": ini, **{k: float(r[k]) for k in SENS_INDICES},
                         "saturated_time": float(r["saturated_time"]), "ended_by": r["ended_by"]})
    return rows


def variation_tables(sens: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """Per variation, a full table (the default run's rows replaced by the variation's) to re-judge the findings on.

    ``J_P_net_mag`` is the magnitude of the net value, the J_P the findings are judged on
    everywhere (:data:`~flexdamp.study.findings.FINDINGS_JP`).
    """
    base = sens[sens["variation"] == DEFAULT][["actuator", "initial", "J", "J_P_net", "J_D"]].copy()
    out = {}
    for label, grp in sens.groupby("variation", sort=False):
        t = base.set_index(["actuator", "initial"]).copy()
        for r in grp.itertuples():
            t.loc[(r.actuator, r.initial), ["J", "J_P_net", "J_D"]] = [r.J, r.J_P_net, r.J_D]
        t = t.reset_index()
        t["J_P_net_mag"] = t["J_P_net"].abs()
        out[label] = t
    return out
