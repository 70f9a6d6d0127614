"""The study in three dimensions (issue 18, Sec. 7.4): bending in two planes, torsion, gyroscopic wheels.

The same runs as the planar study (:func:`flexdamp.simulate.simulate` on the scenario's
``[simulation]``, the scenario's controller, the study's J weights), on the 3-D beam
(:meth:`~flexdamp.scenario.ScenarioBuilder.beam3d`) with 3-D units at the study's nodes:

* proof masses pushing along y and along z at each node,
* reaction wheels about x, y and z at each node (no spin),
* the same wheels with those about the beam axis spinning (a momentum wheel, ``structure.spin_rate``),
* the spatial truss: the Mini-Mast's triangular bay with its six links active, carrying the beam root,
* the spatial truss proof mass: the same bay hanging on the tip, its plate the secondary mass,

from 100 J in the first mode of each bending plane and of torsion, and 20 J in every mode the
units reach. A motion no unit reaches (PBH, :func:`flexdamp.plant.controllable_families`) is left
out of the plant: no gain can damp it, and its rows say so. The spin sweep
(``structure.spin_rates``) gives the gyroscopic splitting of the first bending pair and the
damping and indices it leaves.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from ..actuators import actuator_class, spatial_actuator_class
from ..plant import (
    Plant,
    controllable_families,
    family_coordinates,
    modal_initial_state,
    planar_restriction,
)
from ..scenario import Scenario, ScenarioBuilder
from ..metrics import damping_ratio
from ..simulate import simulate
from .cases import COLUMNS, columns_frame, design_controller, run_case
from .parallel import Ticker, default_jobs, run_jobs
from .reference import table1

__all__ = ["SPATIAL_CASES", "SPATIAL_COLUMNS", "SPATIAL_INITIALS", "SpatialStudy", "run_spatial_study",
           "spatial_findings", "write_spatial_outputs"]

#: (case name, 3-D type, axes (none for the bays: one unit, six links), spinning?)
SPATIAL_CASES = (
    ("proof_mass_3d", "proof_mass_3d", "yz", False),
    ("reaction_wheel_3d", "reaction_wheel_3d", "xyz", False),
    ("momentum_wheel_3d", "reaction_wheel_3d", "xyz", True),
    ("spatial_truss", "spatial_truss", "", False),
    ("spatial_truss_proof_mass", "spatial_truss_proof_mass", "", False),
)
#: (initial condition, family, modes)
SPATIAL_INITIALS = (
    ("bending_y_mode1", "bending_y", 1),
    ("bending_z_mode1", "bending_z", 1),
    ("torsion_mode1", "torsion", 1),
    ("all", None, "all"),
)
_FAMILIES = ("bending_y", "bending_z", "torsion")
#: the momentum-wheel case's runs (torsion is not coupled by a spin about the beam axis: the same as without)
MOMENTUM_INITIALS = ("bending_y_mode1", "all")
TABLE_COLUMNS = ("case", "axes", "spin_rate", "initial", "controllable", "J", "J_P_abs", "J_D", "E0",
                 "peak_voltage", "peak_current", "saturated_time", "energy_audit", "peak_link_stroke", "zeta_bending_y1", "zeta_bending_z1",
                 "zeta_torsion1", "wall_time")

#: What the 3-D tables' own columns are, ``column: (unit, description)`` (the indices and run figures they
#: share with the results tables: :data:`~.cases.COLUMNS`); each CSV's ``<stem>_columns.csv`` is written from it.
SPATIAL_COLUMNS: dict[str, tuple[str, str]] = {
    "case": ("", "the 3-D case: proof_mass_3d, reaction_wheel_3d, momentum_wheel_3d (those wheels, the ones "
                 "about the beam axis spinning), spatial_truss (the bay at the root), spatial_truss_proof_mass (the "
                 "bay on the tip)"),
    "axes": ("", "the axes the units act along (proof masses) or about (wheels); empty for a bay (one unit, six "
                 "links)"),
    "spin_rate": ("rad/s", "the wheels' spin about the beam axis (0: none)"),
    "controllable": ("", "whether the units reach the initial condition's motion (false: not run, no gain damps it)"),
    "peak_link_stroke": ("m", "largest length change of any truss link over the run's samples (empty: no links)"),
    **{f"zeta_{fam}1": ("-", f"closed-loop damping ratio (unsaturated loop) of the eigenvalue most like the first "
                             f"locked {fam} mode (empty: the structure has none)") for fam in _FAMILIES},
    "momentum_per_wheel": ("N m s", "each wheel's angular momentum at the spin rate, wheel_inertia x spin_rate"),
    "f_pair_low_hz": ("Hz", "the lower of the first bending pair of the locked structure, the spin included"),
    "f_pair_high_hz": ("Hz", "the upper of the first bending pair of the locked structure, the spin included"),
    "splitting_hz": ("Hz", "f_pair_high_hz - f_pair_low_hz: the gyroscopic splitting of the pair"),
    "planar": ("", "the planar study's actuator type beside the 3-D units (its mode-1 run, the study case's nodes)"),
    "units": ("", "the 3-D units in the x-y plane compared with it (proof masses along y, wheels about z)"),
    "spatial": ("", "the 3-D bay case beside its planar sibling (its run from the first y-bending mode)"),
    **{f"{k}_{model}": (COLUMNS[k][0], f"{k} of the {what}") for k in ("J", "J_P_abs", "J_D")
       for model, what in (("planar", "planar mode-1 run"), ("3d", "3-D run from the first y-bending mode"))},
    **{f"{k}_rel_diff": ("-", f"|{k}_3d / {k}_planar - 1| (0: the 3-D model in the plane is the planar one)")
       for k in ("J", "J_P_abs", "J_D")},
    "peak_link_stroke_planar": ("m", "peak_link_stroke of the planar mode-1 run"),
    "peak_link_stroke_3d": ("m", "peak_link_stroke of the 3-D run from the first y-bending mode"),
}


@dataclass(frozen=True)
class SpatialStudy:
    """The 3-D table, the spin sweep, the planar check, the truss bays beside their planar siblings,
    the findings and the run times (s)."""

    table: pd.DataFrame
    sweep: pd.DataFrame
    planar_check: pd.DataFrame
    findings: list[dict[str, Any]]
    reached: dict[str, dict[str, bool]]
    wall_time: float
    bay_check: pd.DataFrame = field(default_factory=pd.DataFrame)


def _reduced(plant: Plant) -> tuple[Plant, dict[str, bool]]:
    """The plant without the motions no unit reaches (they cannot be damped; they do not couple)."""
    reach = controllable_families(plant)
    keep = family_coordinates(plant, [f for f, ok in reach.items() if ok])
    return planar_restriction(plant, keep), reach


def _first_damping(plant: Plant, K: np.ndarray) -> dict[str, float | None]:
    """Closed-loop damping ratio (unsaturated loop) of the eigenvalue most like each family's first
    locked mode (mass-weighted participation over ``q``). Not :func:`flexdamp.metrics.modal_damping`'s
    one-to-one matching: a degenerate or gyroscopically split bending pair has eigenvectors that mix
    the two planes, and each plane's mode then takes the better of the pair."""
    lam, vec = np.linalg.eig(plant.A - plant.B @ K)
    osc = lam.imag > 1e-9 * np.abs(lam).max()
    lam, V = lam[osc], vec[: plant.n_q, osc]
    modes, fams = plant.locked_modes().shapes, np.array(plant.locked_families())
    M = plant.M
    vMv = np.einsum("ij,ik,kj->j", V.conj(), M, V).real
    out: dict[str, float | None] = {}
    for fam in _FAMILIES:
        cols = np.nonzero(fams == fam)[0]
        if not cols.size or not lam.size:
            out[f"zeta_{fam}1"] = None
            continue
        phi = modes[:, cols[0]]
        part = np.abs(phi @ M @ V) ** 2 / (phi @ M @ phi * vMv)
        best = lam[int(np.argmax(part))]
        out[f"zeta_{fam}1"] = float(damping_ratio(best))
    return out


def _case_plant(build: ScenarioBuilder, kind: str, axes: str, spin: float) -> tuple[Plant, dict[str, bool]]:
    planar = spatial_actuator_class(kind).planar_kind  # the planar study's case places the units, else its class
    nodes = next((c.nodes for c in build.scenario.study.cases if c.actuator == planar and c.nodes), None)
    nodes = list(nodes or actuator_class(planar).study_nodes(build.scenario.beam_params.n_elements.value))
    plant, reach = _reduced(build.spatial_plant(build.spatial_actuators(kind, nodes, axes, spin_rate=spin)))
    # the truss's modes below structure.truss_modal_cutoff, at least those "all" starts
    return build.modal_reduction(plant, _all_count(build.scenario, plant)), reach


def _all_count(scenario: Scenario, plant: Plant) -> int:
    """How many modes ``all`` starts on the truss: as many as the beam mesh has of the motions reached."""
    n = scenario.beam_params.n_elements.value
    return sum(2 * n if f.startswith("bending") else n for f in set(plant.locked_families()))


def _run(scenario: Scenario, plant: Plant, design, family: str | None, modes) -> tuple[dict[str, Any], Any]:
    energy = scenario.initial.single_mode_energy.value if modes != "all" else scenario.initial.per_mode_energy.value
    if modes == "all" and scenario.structure.truss:  # as many modes as the beam mesh has of these motions
        modes = list(range(1, _all_count(scenario, plant) + 1))
    x0 = modal_initial_state(plant, modes, energy=energy, family=family)
    kw = scenario.simulation_kwargs()
    c = scenario.control
    kw["J_weights"] = (plant.state_weight(c.Q.value), c.R.value * np.eye(plant.n_motors))
    start = time.perf_counter()
    res = simulate(plant, design, x0, **kw)
    i = res.indices
    row = dict(J=i.J, J_P_abs=i.J_P_abs, J_D=i.J_D, E0=res.E0, peak_voltage=float(np.max(res.peak_voltage)),
               peak_current=float(res.peak_current), saturated_time=float(res.saturated_time_any), energy_audit=float(res.energy_audit),
               peak_link_stroke=_peak_link(res), wall_time=time.perf_counter() - start)
    return row, res


def _peak_link(res) -> float | None:
    """The largest length change (m) of any truss link over the run's samples; ``None`` without links."""
    peaks = res.peak_outputs("length_change")
    return max(peaks.values()) if peaks else None


def run_spatial_study(scenario: Scenario, *, progress: Callable[[str, int, int], None] | None = None,
                      jobs: int | None = None) -> SpatialStudy:
    """The 3-D table, the spin sweep and the planar check on ``scenario`` (its ``[structure]`` constants);
    the table's runs on ``jobs`` local processes (default :func:`~.parallel.default_jobs`)."""
    workers = jobs or default_jobs()
    start = time.perf_counter()
    build = ScenarioBuilder(scenario)
    spin = scenario.structure.spin_rate.value
    rates = list(scenario.structure.spin_rates.value)
    total = sum(len(MOMENTUM_INITIALS if spinning else SPATIAL_INITIALS) for *_, spinning in SPATIAL_CASES)
    total += len(rates) + 2 + len(_BAY_CASES)  # the sweep, the planar check's two runs, the bay check
    tick = Ticker(progress, total)

    rows, reached, pending = [], {}, []
    for name, kind, axes, spinning in SPATIAL_CASES:
        rate = spin if spinning else 0.0
        plant, reach = _case_plant(build, kind, axes, rate)
        reached[name] = reach
        design = design_controller(scenario, plant)
        damping = _first_damping(plant, design.K)
        for initial, family, modes in SPATIAL_INITIALS:
            if spinning and initial not in MOMENTUM_INITIALS:
                continue
            base = dict(case=name, axes=axes, spin_rate=rate, initial=initial,
                        controllable=bool(family is None or reach.get(family, False)), **damping)
            rows.append(base)
            if base["controllable"]:
                pending.append((len(rows) - 1, lambda p=plant, d=design, f=family, m=modes: _run(scenario, p, d, f, m)[0]))
            else:
                tick(f"{name} {initial} (not reached)")

    def finished(i: int, row: dict[str, Any]) -> None:
        r = rows[pending[i][0]]
        r.update(row)
        tick(f"{r['case']} {r['initial']}")

    run_jobs([job for _, job in pending], workers=workers, done=finished)
    table = pd.DataFrame(rows).reindex(columns=list(TABLE_COLUMNS))
    sweep = _spin_sweep(scenario, build, rates, tick, table)
    check = _planar_check(scenario, build, tick)
    bays = _bay_check(scenario, table, tick)
    study = SpatialStudy(table, sweep, check, [], reached, 0.0, bays)
    findings = spatial_findings(study)
    return SpatialStudy(table, sweep, check, findings, reached, time.perf_counter() - start, bays)


def _gyro_pair(plant: Plant) -> tuple[float, float]:
    """The first bending pair (Hz) of the structure with the units locked, spin included (``M, G, K``)."""
    b = plant.beam_coordinates
    M, K = plant.M[np.ix_(b, b)], plant.K[np.ix_(b, b)]
    G = np.zeros_like(M) if plant.G is None else plant.G[np.ix_(b, b)]
    n = len(b)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(M, K), -np.linalg.solve(M, G)]])
    w = np.sort(np.abs(np.linalg.eigvals(A).imag))[::2] / (2 * np.pi)
    return float(w[0]), float(w[1])


def _spin_sweep(scenario: Scenario, build: ScenarioBuilder, rates: list[float], tick,
                table: pd.DataFrame) -> pd.DataFrame:
    """Per spin rate: the locked first bending pair (split by the spin), the closed-loop damping of
    each plane's first mode, and the indices from the first y-bending mode (the run is made for the
    smallest and largest rates; the table's runs are reused at 0 and ``structure.spin_rate``)."""
    rows = []
    wheels = {name for name, kind, *_ in SPATIAL_CASES if kind == "reaction_wheel_3d"}
    ran = {float(r.spin_rate): r for r in table[table.initial == "bending_y_mode1"].itertuples() if r.case in wheels}
    run_at = {min(rates), max(rates)}
    I2 = scenario.actuator_values("reaction_wheel")["wheel_inertia"]
    for rate in rates:
        plant, _ = _case_plant(build, "reaction_wheel_3d", "xyz", rate)
        design = design_controller(scenario, plant)
        f1, f2 = _gyro_pair(plant)
        row = dict(spin_rate=rate, momentum_per_wheel=I2 * rate, f_pair_low_hz=f1, f_pair_high_hz=f2,
                   splitting_hz=f2 - f1, **_first_damping(plant, design.K))
        if float(rate) in ran:
            r = ran[float(rate)]
            row.update(J=r.J, J_P_abs=r.J_P_abs, J_D=r.J_D, energy_audit=r.energy_audit)
        elif rate in run_at:
            run, _ = _run(scenario, plant, design, "bending_y", 1)
            row.update({k: run[k] for k in ("J", "J_P_abs", "J_D", "energy_audit")})
        rows.append(row)
        tick(f"spin {rate:g} rad/s")
    return pd.DataFrame(rows)


def _planar_check(scenario: Scenario, build: ScenarioBuilder, tick) -> pd.DataFrame:
    """The planar study's mode-1 runs beside 3-D runs of the same units in the x-y plane (proof masses
    along y, wheels about z) from the first y-bending mode: the planar study as a special case."""
    rows = []
    for planar, kind, axis in (("proof_mass", "proof_mass_3d", "y"), ("reaction_wheel", "reaction_wheel_3d", "z")):
        r = run_case(scenario, planar, None, "mode1").row
        plant, _ = _case_plant(build, kind, axis, 0.0)
        t, _ = _run(scenario, plant, design_controller(scenario, plant), "bending_y", 1)
        rows.append(dict(planar=planar, units=f"{kind} along/about {axis}", J_planar=r["J"], J_3d=t["J"],
                         **{f"{k}_rel_diff": abs(t[k] / r[k] - 1) for k in ("J", "J_P_abs", "J_D")}))
        tick(f"planar check {planar} mode1")
    return pd.DataFrame(rows)


#: the cases of a type without an axis (a truss bay: one unit acting in every direction), by kind
_BAY_CASES = {name: kind for name, kind, *_ in SPATIAL_CASES if not spatial_actuator_class(kind).takes_axis()}


def _bay_check(scenario: Scenario, table: pd.DataFrame, tick) -> pd.DataFrame:
    """The truss bays beside their planar siblings: the planar study's mode-1 run and the 3-D run from
    the first y-bending mode. Not a special case (six links and motors against three; the 3-D bay
    also moves out of the plane), so the numbers differ: how much is the finding (``J_vs_planar``,
    ``J_P_abs_vs_planar``, ``J_D_vs_planar``: 3-D / planar, :data:`~.cases.COLUMNS`)."""
    rows = []
    for name, kind in _BAY_CASES.items():
        planar = spatial_actuator_class(kind).planar_kind
        run = run_case(scenario, planar, None, "mode1")
        r = run.row
        t = table[(table.case == name) & (table.initial == "bending_y_mode1")].iloc[0]
        rows.append(dict(planar=planar, spatial=name, J_planar=r["J"], J_3d=t.J, J_P_abs_planar=r["J_P_abs"],
                         J_P_abs_3d=t.J_P_abs, J_D_planar=r["J_D"], J_D_3d=t.J_D,
                         **{f"{k}_vs_planar": t[k] / r[k] for k in ("J", "J_P_abs", "J_D")},
                         peak_link_stroke_planar=_peak_link(run.result), peak_link_stroke_3d=t.peak_link_stroke))
        tick(f"bay check {planar} mode1")
    return pd.DataFrame(rows)


def spatial_findings(study: SpatialStudy) -> list[dict[str, Any]]:
    """What the 3-D runs say: who controls torsion (and axial motion), whether the planar ranking
    survives, what spin does."""
    t, out = study.table, []
    for family in ("torsion", "axial"):
        reach = {c: r[family] for c, r in study.reached.items()}
        out.append(dict(claim=f"which actuators control {family} at all" + (
                            "" if family == "torsion" else " (no initial condition of its own: in `all` only)"),
                        result=", ".join(f"{c}: {'yes' if ok else 'no'}" for c, ok in reach.items()), holds=None))
    planar_of = {name: spatial_actuator_class(kind).planar_kind for name, kind, _, spinning in SPATIAL_CASES
                 if not spinning}
    ref = table1()
    mode1 = ref[ref.initial == "mode1"].set_index("actuator").J
    planar_order = sorted((c for c in planar_of if planar_of[c] in mode1.index), key=lambda c: mode1[planar_of[c]])
    ranking = {}
    for initial in ("bending_y_mode1", "bending_z_mode1", "all"):
        sub = t[(t.initial == initial) & t.case.isin(planar_order) & t.controllable]
        ranking[initial] = list(sub.sort_values("J").case)
    order_text = " < ".join(planar_of[c].replace("_", " ") for c in planar_order)
    bending_holds = ranking["bending_y_mode1"] == planar_order and ranking["bending_z_mode1"] == planar_order
    out.append(dict(claim=f"the planar ranking by J (Table 1, mode 1: {order_text}) survives in 3-D "
                          "(from each plane's first bending mode)",
                    result="; ".join(f"{k}: {' < '.join(v)}" for k, v in ranking.items()),
                    holds=bool(bending_holds)))
    s = study.sweep.sort_values("spin_rate")
    if len(s) > 1:
        lo, hi = s.iloc[0], s.iloc[-1]
        out.append(dict(claim="a spin bias splits the first bending pair and changes its damping",
                        result=(f"at {hi.spin_rate:g} rad/s (h = {hi.momentum_per_wheel:g} N m s per wheel) the pair "
                                f"splits by {hi.splitting_hz:.3g} Hz ({hi.f_pair_low_hz:.4g} / {hi.f_pair_high_hz:.4g} "
                                f"Hz); first y-bending damping {lo.zeta_bending_y1:.3g} -> {hi.zeta_bending_y1:.3g}, "
                                f"J {lo.J:.3g} -> {hi.J:.3g}"),
                        holds=bool(hi.splitting_hz > 1e-3 * hi.f_pair_low_hz)))
    if len(study.bay_check):
        out.append(dict(claim="the spatial truss bays (six links, six motors) beside their planar siblings (three) "
                              "from the first y-bending mode",
                        result="; ".join(f"{r.spatial}: J {r.J_3d:.4g} vs {r.J_planar:.4g} planar (x{r.J_vs_planar:.3g}), "
                                         f"J_P_abs x{r.J_P_abs_vs_planar:.3g}, J_D x{r.J_D_vs_planar:.3g}"
                                         for r in study.bay_check.itertuples()),
                        holds=None))
    if len(study.planar_check):
        worst = float(study.planar_check[["J_rel_diff", "J_D_rel_diff", "J_P_abs_rel_diff"]].max().max())
        out.append(dict(claim="the 3-D runs from a y-bending mode reproduce the planar study's mode-1 runs",
                        result=f"largest relative difference in J, J_D, J_P_abs: {worst:.2e}", holds=bool(worst < 1e-9)))
    return out


def write_spatial_outputs(out, study: SpatialStudy, planar_time: float | None = None,
                          scenario: Scenario | None = None, animate: bool = False) -> dict[str, Any]:
    """``spatial_table.csv``, ``spin_sweep.csv``, ``planar_check.csv``, ``bay_check.csv`` (each beside its
    ``<stem>_columns.csv``: :data:`SPATIAL_COLUMNS`), ``spatial.json`` and ``spatial.md`` in ``out``; with
    ``scenario``, also ``modes3d.png`` (the wheel case's locked modes, :func:`mode_shape_figure`), and with
    ``animate`` a GIF of each case's controlled response from ``all`` (``anim_<case>.gif``, one more run per
    case: :func:`~.animation.response_gif`)."""
    import json
    from pathlib import Path

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    files = {}
    for name, df in (("spatial_table.csv", study.table), ("spin_sweep.csv", study.sweep),
                     ("planar_check.csv", study.planar_check), ("bay_check.csv", study.bay_check)):
        df.to_csv(out / name, index=False)
        files[name] = out / name
        units = name.replace(".csv", "_columns.csv")  # the units a CSV header cannot carry
        columns_frame(df.columns, own=SPATIAL_COLUMNS).to_csv(out / units, index=False)
        files[units] = out / units
    clean = lambda df: json.loads(df.drop(columns=["wall_time"], errors="ignore").to_json(orient="records"))
    doc = {"table": clean(study.table), "spin_sweep": clean(study.sweep), "planar_check": clean(study.planar_check),
           "bay_check": clean(study.bay_check), "findings": study.findings, "reached": study.reached, "wall_time_s": study.wall_time}
    (out / "spatial.json").write_text(json.dumps(doc, indent=1), encoding="utf-8")
    files["spatial.json"] = out / "spatial.json"
    fmt = lambda v: "" if v is None or (isinstance(v, float) and not np.isfinite(v)) else (
        f"{v:.4g}" if isinstance(v, float) else str(v))
    lines = ["# The study in three dimensions", "",
             ("Proof masses along y and z, reaction wheels about x, y and z, at the study's nodes; the momentum "
             "wheel case spins the wheels about the beam axis; the spatial truss (the triangular bay, six "
             "active links) carries the beam root and the spatial truss proof mass hangs on the tip. A motion "
             "no unit reaches is left out of the plant (`controllable = False`: no gain damps it; its energy "
             "stays)."), ""]
    cols = [c for c in TABLE_COLUMNS if c != "wall_time"]
    lines += ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    lines += ["| " + " | ".join(fmt(r[c]) for c in cols) + " |" for r in study.table.to_dict("records")]
    lines += ["", "## Spin-bias sweep (wheels about the beam axis)", ""]
    sc = list(study.sweep.columns)
    lines += ["| " + " | ".join(sc) + " |", "|" + "---|" * len(sc)]
    lines += ["| " + " | ".join(fmt(r[c]) for c in sc) + " |" for r in study.sweep.to_dict("records")]
    lines += ["", "## The planar study as a special case", ""]
    pc = list(study.planar_check.columns)
    lines += ["| " + " | ".join(pc) + " |", "|" + "---|" * len(pc)]
    lines += ["| " + " | ".join(fmt(r[c]) for c in pc) + " |" for r in study.planar_check.to_dict("records")]
    if len(study.bay_check):
        lines += ["", "## The truss bays beside their planar siblings (not a special case: six links against three)",
                  ""]
        bc = list(study.bay_check.columns)
        lines += ["| " + " | ".join(bc) + " |", "|" + "---|" * len(bc)]
        lines += ["| " + " | ".join(fmt(r[c]) for c in bc) + " |" for r in study.bay_check.to_dict("records")]
        lines += ["", f"J_vs_planar: {COLUMNS['J_vs_planar'][1]}; J_P_abs_vs_planar and J_D_vs_planar the same "
                      "for J_P_abs and J_D."]
    lines += ["", "## Findings", ""] + [f"- {f['claim']}: {f['result']}"
                                         + ("" if f["holds"] is None else f" ({'holds' if f['holds'] else 'does not hold'})")
                                         for f in study.findings]
    lines += ["", f"Run time of the 3-D study: {study.wall_time:.0f} s"
              + ("" if planar_time is None else f" (planar study on this machine: {planar_time:.0f} s)")]
    if scenario is not None:
        build = ScenarioBuilder(scenario)
        nodes = list(actuator_class("reaction_wheel").study_nodes(scenario.beam_params.n_elements.value))
        mode_shape_figure(build.spatial_plant(build.spatial_actuators("reaction_wheel_3d", nodes, "xyz")),
                          out / "modes3d.png")
        files["modes3d.png"] = out / "modes3d.png"
        lines += ["", "![The first locked modes with the wheels (3-D)](modes3d.png)"]
        if animate:
            from .animation import response_gif

            lines += ["", "## Controlled responses (from all modes, the first 8 s)", ""]
            for name, kind, axes, spinning in SPATIAL_CASES:
                plant, _ = _case_plant(build, kind, axes, scenario.structure.spin_rate.value if spinning else 0.0)
                _, res = _run(scenario, plant, design_controller(scenario, plant), None, "all")
                gif = response_gif(plant, res, out / f"anim_{name}.gif", title=name.replace("_", " "))
                files[gif.name] = gif
                lines += [f"- [{name}](anim_{name}.gif)"]
    (out / "spatial.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    files["spatial.md"] = out / "spatial.md"
    return files


def mode_shape_figure(plant: Plant, path, n_modes: int = 6) -> None:
    """The first ``n_modes`` locked modes of a 3-D plant in 3-D (axis, deflected axis, and a bar
    across the section at each node showing the torsion), written as a PNG to ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    modes, fams = plant.locked_modes(), plant.locked_families()
    beam, G = plant.beam, plant.nodal_map
    x = beam.node_positions
    fig = plt.figure(figsize=(12, 7))
    for j in range(min(n_modes, len(fams))):
        nodal = (G @ modes.shapes[:, j]).reshape(beam.n_nodes, 6)  # u, y, z, phi, beta, gamma
        lateral, twist = np.abs(nodal[:, 1:3]).max(), np.abs(nodal[:, 3]).max()
        scale = 0.15 * beam.length / lateral if lateral > 1e-9 * twist else 0.0
        turn = 0.6 / twist if twist > 1e-9 * lateral else 0.0  # the largest section rotation drawn at 0.6 rad
        ax = fig.add_subplot(2, 3, j + 1, projection="3d")
        ax.plot(x, 0 * x, 0 * x, "k--", lw=0.8)
        ax.plot(x + scale * nodal[:, 0], scale * nodal[:, 1], scale * nodal[:, 2], "C0-o", ms=3)
        for k in range(beam.n_nodes):  # a 2 m bar across the section, turned by the torsion
            phi = turn * nodal[k, 3]
            ax.plot([x[k]] * 2, [scale * nodal[k, 1] - np.cos(phi), scale * nodal[k, 1] + np.cos(phi)],
                    [scale * nodal[k, 2] - np.sin(phi), scale * nodal[k, 2] + np.sin(phi)], "C1-", lw=1)
        ax.set_title(f"mode {j + 1}: {fams[j].replace('_', ' ')}, {modes.frequencies_hz[j]:.3g} Hz", fontsize=9)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y")
        ax.set_zlabel("z")
        lim = 0.2 * beam.length
        ax.set_ylim(-lim, lim)
        ax.set_zlim(-lim, lim)
    fig.suptitle("Locked modes of the 3-D beam (units held), deflection scaled to 0.15 L; orange bars: section "
                 "rotation (largest drawn at 0.6 rad)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
