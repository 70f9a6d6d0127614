"""How the actuators as built move the study's cells: 1 % structural damping, an amplifier current
limit, proof-mass end stops, an amplifier slew rate and the motor inductance, each alone, against
the study's idealised case.

Each effect is switched on alone from the scenario, for each actuator system and initial condition,
and the run's ``J``, ``J_P_abs`` and ``J_D`` are compared with the idealised run (exact engine).
Structural damping runs on the exact engine; the current limit, the stops, the slew rate and the
inductance only on Radau
(:class:`~flexdamp.simulate.Hardware`), so the idealised case is also run on Radau at the same
tolerance: its difference from the exact engine is the method's share of every change listed.

The settings (:data:`EFFECTS`):

* damping: ``beam.damping_ratio = 0.01`` on every mode (the low end of a truss-beam's 1-2 %);
* current limit: ``I_max = V_max / (4 R_a)`` (10.9 A with the default motor), a quarter of the stall
  current at the supply voltage: a 10 A-class servo amplifier, where the idealised runs draw up to
  the full ``V_max / R_a`` (43.5 A) the moment the loop closes;
* stroke limit: end stops at +-0.02 m on every proof mass (the idealised mode-1 run moves the tip
  unit 0.037 m, the middle one 0.025 m): a proof-mass actuator's few centimetres of travel;
* slew rate: ``V_max / 1 ms`` (1e5 V/s with the default supply): full voltage in a millisecond, a
  slow amplifier stage (a linear servo amplifier slews 1-10 V/us, so this is a pessimistic case),
  where the idealised loop jumps to the limit the moment it closes;
* inductance: ``L_a = R_a x 2 ms`` (4.6 mH with the default motor): an electrical time constant
  of 2 ms, typical of a brushed servo motor of this torque constant (about 1-5 ms), a current
  state per motor from ``i(0) = 0``.

The damping, current-limit, stroke, slew-rate and inductance settings are ``assumed`` (the study's
actuators are ideal): each is stated in the table's ``setting`` column.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from typing import Any

import pandas as pd

from ..scenario import Param, Scenario
from .cases import prepare, relative_change, run_case

__all__ = ["AS_BUILT_COLUMNS", "AS_BUILT_INITIALS", "EFFECTS", "REALISM_COLUMNS", "STROKE_LIMIT", "as_built_blocks",
           "as_built_table", "current_limit", "damped_scenario", "inductance", "linear_growth_rate",
           "realism_table", "report_blocks", "slew_rate"]

#: The proof masses' end stops (m from centre).
STROKE_LIMIT = 0.02
#: The damping ratio of every beam mode.
DAMPING = 0.01
#: Radau's relative tolerance for the hardware runs (its difference from the exact engine on the
#: idealised case is listed beside them).
RTOL = 1e-6
#: The slew-rate setting: full supply voltage in this time (s).
SLEW_TIME = 1e-3
#: The inductance setting: the electrical time constant ``L_a / R_a`` (s).
ELECTRICAL_TAU = 2e-3
#: The effects, in the table's order.
EFFECTS = ("ideal", "ideal (radau)", "damping 1 %", "current limit", "stroke limit", "slew rate", "inductance")
REALISM_COLUMNS = ("actuator", "initial", "effect", "setting", "integrator", "J", "J_P_abs", "J_D", "J_change",
                   "J_P_abs_change", "J_D_change", "peak_current_A", "peak_stroke_m", "J_stop", "energy_audit",
                   "ended_by", "linear_growth_rate", "wall_time")


#: The initial conditions of the default report's as-built rows: the study's mode-1 cells.
AS_BUILT_INITIALS = ("mode1",)
#: Columns of :func:`as_built_table`: the idealised run's index (``*_ideal``), the damped run's
#: and the relative change ``damped / ideal - 1`` (:func:`change`).
AS_BUILT_COLUMNS = ("actuator", "nodes", "controller", "initial", "J_ideal", "J", "J_change", "J_P_abs_ideal",
                    "J_P_abs", "J_P_abs_change", "J_D_ideal", "J_D", "J_D_change", "energy_audit", "ended_by")



def damped_scenario(scenario: Scenario) -> Scenario | None:
    """``scenario`` with :data:`DAMPING` on every beam mode, or ``None`` when ``scenario`` is not
    the idealised case the change is measured from (its beam already damped, or ``[hardware]`` on)."""
    z = scenario.beam_params.damping_ratio.value
    damped = any(v != 0 for v in z) if isinstance(z, list) else z != 0
    if damped or scenario.hardware.active:
        return None
    return _damped(scenario, DAMPING)


def as_built_table(ideal: Iterable[dict[str, Any]], damped: Iterable[dict[str, Any]]) -> pd.DataFrame:
    """The damped runs' ``J``, ``J_P_abs`` and ``J_D`` beside the idealised runs' (matched on
    actuator, controller and initial condition), :data:`AS_BUILT_COLUMNS`."""
    base = {(r["actuator"], r["controller"], r["initial"]): r for r in ideal}
    rows = []
    for r in damped:
        b = base[(r["actuator"], r["controller"], r["initial"])]
        row = {k: r[k] for k in ("actuator", "nodes", "controller", "initial", "energy_audit", "ended_by")}
        for k in ("J", "J_P_abs", "J_D"):
            row.update({f"{k}_ideal": b[k], k: r[k], f"{k}_change": relative_change(r[k], b[k])})
        rows.append(row)
    return pd.DataFrame(rows, columns=list(AS_BUILT_COLUMNS))


def current_limit(scenario: Scenario) -> float:
    """``V_max / (4 R_a)`` (A): the current limit the table uses."""
    m = scenario.motor_params
    return float(m.V_max.value) / (4.0 * float(m.R_a.value))


def slew_rate(scenario: Scenario) -> float:
    """``V_max / SLEW_TIME`` (V/s): the slew-rate limit the table uses."""
    return float(scenario.motor_params.V_max.value) / SLEW_TIME


def inductance(scenario: Scenario) -> float:
    """``R_a ELECTRICAL_TAU`` (H): the armature inductance the table uses."""
    return float(scenario.motor_params.R_a.value) * ELECTRICAL_TAU


def linear_growth_rate(scenario: Scenario, plant, design, hardware: dict[str, Any] | None = None) -> float:
    """The largest real part (1/s) of the unsaturated loop's eigenvalues with ``hardware`` (a dict of
    :class:`~flexdamp.simulate.Hardware` fields; its added states, the currents through an
    inductance and the slew amplifier's, included: :meth:`~flexdamp.simulate.hardware.HardwareModel.linear_matrix`).
    Positive: the gain, designed for the ideal motor, does not hold the small-signal loop, which then
    grows until the limits hold it (the table does not run it)."""
    import numpy as np

    from ..simulate import Hardware
    from ..simulate.hardware import HardwareModel
    from ..simulate.loop import ClosedLoop

    c = scenario.control
    loop = ClosedLoop(plant, design.K, plant.state_weight(c.Q.value), c.R.value * np.eye(plant.n_motors),
                      V_max=np.full(plant.n_motors, float(scenario.motor_params.V_max.value)))
    A = HardwareModel(loop, Hardware(**(hardware or {}))).linear_matrix()
    return float(np.linalg.eigvals(A).real.max())


def _has_stroke(kind: str) -> bool:
    from ..actuators import actuator_class

    return getattr(actuator_class(kind), "motion", None) == "lateral"


def realism_table(scenario: Scenario, initials: Iterable[str] = ("mode1",), kinds: Iterable[str] | None = None,
                  progress: Callable[[str, int, int], None] | None = None, rtol: float = RTOL,
                  effects: Iterable[str] | None = None) -> pd.DataFrame:
    """Every effect of :data:`EFFECTS` (or of ``effects``, in :data:`EFFECTS`' order; the
    idealised run, every change's base, always) on every case (and ``initials``), beside the
    idealised run.

    Returns
    -------
    pandas.DataFrame
        :data:`REALISM_COLUMNS`: the indices, their relative change from the idealised (exact) run
        (``J_change = (J - J_ideal) / |J_ideal|``, :func:`.cases.relative_change`), the peak current (A) and stroke (m) of the hardware runs,
        the stops' energy ``J_stop`` (J), the energy audit and the wall time (s).
    """
    damped = _damped(scenario, DAMPING)
    I_max, S, L_a = current_limit(scenario), slew_rate(scenario), inductance(scenario)
    chosen = set(EFFECTS if effects is None else effects) | {"ideal"}
    unknown = sorted(chosen - set(EFFECTS))
    if unknown:
        raise ValueError(f"effects: unknown effect {unknown[0]!r}; allowed: {', '.join(EFFECTS)}")
    cases = [c for c in scenario.cases() if kinds is None or c.actuator in set(kinds)]
    initials = list(initials)
    plan = []
    for case in cases:
        for ini in initials:
            plan += [(case, ini, e) for e in EFFECTS
                     if e in chosen and (e != "stroke limit" or _has_stroke(case.actuator))]
    rows: list[dict[str, Any]] = []
    prepared: dict[tuple[str, bool], Any] = {}
    ideal: dict[tuple[str, str], dict[str, Any]] = {}
    for n, (case, ini, effect) in enumerate(plan, 1):
        sc = damped if effect == "damping 1 %" else scenario
        key = (case.actuator, sc is damped)
        if key not in prepared:
            prepared[key] = prepare(sc, case.actuator, case.nodes)
        kw: dict[str, Any] = {"method": "exact", "options": {}}
        setting = ""
        if effect == "ideal (radau)":
            kw = {"method": "radau", "options": {"rtol": rtol}}
            setting = f"rtol {rtol:g}"
        elif effect == "damping 1 %":
            setting = f"beam.damping_ratio = {DAMPING:g}"
        elif effect == "current limit":
            kw = {"method": "radau", "options": {"rtol": rtol}, "hardware": {"current_limit": I_max}}
            setting = f"I_max = V_max / (4 R_a) = {I_max:.3g} A"
        elif effect == "stroke limit":
            kw = {"method": "radau", "options": {"rtol": rtol}, "hardware": {"stroke_limit": STROKE_LIMIT}}
            setting = f"stops at +-{STROKE_LIMIT:g} m"
        elif effect == "slew rate":
            kw = {"method": "radau", "options": {"rtol": rtol}, "hardware": {"slew_rate": S}}
            setting = f"V' <= V_max / {1e3 * SLEW_TIME:g} ms = {S:.3g} V/s"
        elif effect == "inductance":
            kw = {"method": "radau", "options": {"rtol": rtol}, "hardware": {"inductance": L_a}}
            setting = f"L_a = R_a x {1e3 * ELECTRICAL_TAU:g} ms = {L_a:.3g} H"
        growth = linear_growth_rate(sc, *prepared[key], kw.get("hardware"))
        start = time.perf_counter()
        if growth > 0:  # the gain, designed for the ideal motor, does not hold the small-signal loop
            row = {"actuator": case.actuator, "initial": ini, "effect": effect, "setting": setting,
                   "integrator": kw["method"], "J": None, "J_P_abs": None, "J_D": None, "energy_audit": None,
                   "ended_by": f"not run: the unsaturated loop grows at {growth:.3g} 1/s", "peak_current_A": None,
                   "peak_stroke_m": None, "J_stop": None, "wall_time": 0.0}
        else:
            res = run_case(sc, case.actuator, case.nodes, ini, prepared=prepared[key], **kw)
            r, stats = res.row, res.result.stats
            row = {"actuator": case.actuator, "initial": ini, "effect": effect, "setting": setting,
                   "integrator": r["integrator"],
                   **{k: r[k] for k in ("J", "J_P_abs", "J_D", "energy_audit", "ended_by")},
                   "peak_current_A": stats.peak_current_A, "peak_stroke_m": stats.peak_stroke_m,
                   "J_stop": res.result.indices.J_stop, "wall_time": time.perf_counter() - start}
        row["linear_growth_rate"] = growth
        if effect == "ideal":
            ideal[(case.actuator, ini)] = row
        base = ideal[(case.actuator, ini)]
        for k in ("J", "J_P_abs", "J_D"):
            row[f"{k}_change"] = relative_change(row[k], base[k])
        rows.append(row)
        if progress is not None:
            progress(f"{case.actuator} {ini} {effect}", n, len(plan))
    return pd.DataFrame(rows, columns=list(REALISM_COLUMNS))


def _damped(scenario: Scenario, ratio: float) -> Scenario:
    """``scenario`` with every beam mode damped at ``ratio`` (a valid value: no new checks needed)."""
    beam = scenario.beam_params.model_copy(update={"damping_ratio": Param(
        value=ratio, unit="", source="assumed", note="the realism table's structural damping")})
    return scenario.model_copy(update={"beam_params": beam})


def _pct(v: Any) -> str:
    return "-" if v is None else f"{100 * v:+.3g} %"


def report_blocks(table: pd.DataFrame) -> list[tuple]:
    """The report's section on the table: a heading, a sentence on the settings, the table."""
    from ..actuators import display_name
    from .tables import fmt

    def _f(v: Any, digits: int = 3) -> str:  # the report's number format (report imports this module)
        return "-" if v is None else fmt(v, digits)

    rows = [{k: (None if not isinstance(v, str) and pd.isna(v) else v) for k, v in r.items()}
            for r in table.to_dict(orient="records")]  # no NaN in a report: a dash
    I_set = next((r["setting"] for r in rows if r["effect"] == "current limit"), "")
    S_set = next((r["setting"] for r in rows if r["effect"] == "slew rate"), "")
    L_set = next((r["setting"] for r in rows if r["effect"] == "inductance"), "")
    blocks: list[tuple] = [
        ("h", 2, "The actuators as built: damping, current limit, end stops, slew rate, inductance"),
        ("p", "Each effect alone, against the study's idealised case (exact engine; change = (ours - idealised) / |idealised|). "
              f"Damping: {DAMPING:g} on every beam mode (exact engine). Current limit: {I_set}, a quarter of the "
              "stall current at the supply voltage (a 10 A-class amplifier). End stops: +-"
              f"{STROKE_LIMIT:g} m on every proof mass, a stiff spring-damper contact whose take is J_stop. "
              f"Slew rate: {S_set}, full voltage in a millisecond (a slow amplifier stage). Inductance: {L_set}, "
              "a 2 ms electrical time constant (a current state per motor, from rest). The "
              "hardware runs are Radau's; 'ideal (radau)' is the idealised case on Radau at the same tolerance, "
              "the method's share of each change. Peak current and stroke are at Radau's accepted steps."),
        ("table", ["actuator", "initial", "effect", "J", "J change", "J_P_abs (J)", "J_P_abs change", "J_D (J s)",
                   "J_D change", "peak current (A)", "peak stroke (m)", "J_stop (J)", "ended by"],
         [[display_name(r["actuator"]), r["initial"], r["effect"], _f(r["J"]), _pct(r["J_change"]), _f(r["J_P_abs"]),
           _pct(r["J_P_abs_change"]), _f(r["J_D"]), _pct(r["J_D_change"]), _f(r["peak_current_A"]),
           _f(r["peak_stroke_m"]), _f(r["J_stop"]), r["ended_by"]] for r in rows]),
    ]
    return blocks


def as_built_blocks(record: dict[str, Any], name: Callable[[str], str]) -> list[tuple]:
    """The default report's short section on ``results.json``'s ``as_built`` (``record``):
    the 1 % damping cells beside the idealised ones, and where the hardware rows are.
    ``name`` maps an actuator kind to its display name."""
    from .tables import fmt

    def _f(v: Any) -> str:
        return "-" if v is None else fmt(v, 3)

    blocks: list[tuple] = [("h", 2, "As built: structural damping")]
    if record.get("skipped"):
        return blocks + [("p", f"Not run: {record['skipped']}.")]
    ini = " and ".join(record["initials"])
    blocks.append(("p", f"The study's plant is undamped; a truss-beam as built has about 1-2 % modal damping. "
                        f"Below, {record['setting']} ({record['controller']}, initial {ini}, {record['integrator']} "
                        "engine: the damping is a term of C, the gain redesigned on the damped plant), beside the "
                        "idealised runs of Table 1; change = (damped - idealised) / |idealised|. The amplifier current limit and "
                        "the proof-mass end stops (and the slew rate and inductance) are modelled on Radau only, "
                        "not by the exact engine: their rows are in the section 'The actuators as built' that "
                        "`flexdamp study --realism` adds (opt-in: slow Radau runs)."))
    blocks.append(("table", ["actuator", "controller", "initial", "J ideal", "J damped", "J change", "J_P_abs ideal (J)",
                             "J_P_abs damped (J)", "J_P_abs change", "J_D ideal (J s)", "J_D damped (J s)",
                             "J_D change"],
                   [[name(r["actuator"]), r["controller"], r["initial"], _f(r["J_ideal"]), _f(r["J"]),
                     _f(r["J_change"]), _f(r["J_P_abs_ideal"]), _f(r["J_P_abs"]), _f(r["J_P_abs_change"]),
                     _f(r["J_D_ideal"]), _f(r["J_D"]), _f(r["J_D_change"])] for r in record["rows"]]))
    return blocks
