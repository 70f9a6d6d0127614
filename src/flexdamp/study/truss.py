"""The bar-by-bar truss beside the study's equivalent beam (issue 18, item 5).

Three tables, each a :class:`pandas.DataFrame`:

* :func:`equivalent_table`: the beam constants of the default scenario (``[beam]``, ``[structure]``)
  beside those the truss gives (:func:`flexdamp.structure.equivalent_beam`, unit-load cases);
* :func:`frequency_table`: the two models' natural frequencies side by side, motion by motion, with
  the steps between them (Euler-Bernoulli with the truss's constants, then Timoshenko with its shear,
  rotary inertia and the tip level's half bay of mass, then the truss between rigid plates, then the
  truss joint by joint), and the truss's first local mode;
* :func:`index_table` (costly: opt-in): the mode-1 proof-mass and reaction-wheel cells on the beam,
  on the beam meshed at the truss's levels, and on the truss, planar and in 3-D.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np
import pandas as pd
import scipy.linalg as sla

from ..scenario import Scenario, ScenarioBuilder, scenario_from_dict
from ..structure import Beam3D, TrussBeam, bending_cantilever_frequencies, equivalent_beam
from ..structure.truss import classify_modes, timoshenko_cantilever_frequencies
from .cases import columns_frame, design_controller, run_case

__all__ = ["equivalent_table", "frequency_table", "index_table", "truss_report", "TRUSS_COLUMNS", "truss_columns"]

#: The unit of a column whose unit is its row's (``truss_equivalent.csv``: each quantity its own).
_ROW_UNIT = "(unit column)"

#: What each column of ``flexdamp truss``'s CSVs is, ``{csv name: {column: (unit, description)}}`` (a name two
#: tables share may differ between them: ``truss`` is in Hz in one, in its row's unit in the other); the
#: results tables' columns (``actuator``, ``nodes``, the indices) are :data:`~.cases.COLUMNS`'.
TRUSS_COLUMNS: dict[str, dict[str, tuple[str, str]]] = {
    "truss_equivalent.csv": {
        "quantity": ("", "the beam constant: EI_y, EI_z (bending stiffness), GA_y, GA_z (shear), GJ (torsion), EA "
                         "(axial), mass_per_length, polar_inertia and rotary_inertia (per length)"),
        "unit": ("", "the quantity's unit"),
        "beam_model": (_ROW_UNIT, "the scenario's value (inf: the beam has none, it is rigid in shear)"),
        "truss": (_ROW_UNIT, "the truss's equivalent value (unit-load cases: flexdamp.structure.equivalent_beam)"),
        "ratio": ("-", "truss / beam_model (empty where beam_model is 0 or inf)"),
        "note": ("", "where the scenario's value comes from"),
    },
    "truss_frequencies.csv": {
        "motion": ("", "bending_y, bending_z, torsion or axial; local: the truss's first mode that is mostly its "
                       "triangles' own stretch"),
        "mode": ("-", "the mode's number within its motion (1: the first)"),
        "beam_model": ("Hz", "the scenario's beam on beam.n_elements elements (bending_y: the planar beam; the "
                             "other motions: its 3-D frame beam)"),
        "beam_converged": ("Hz", "the same constants on 64 elements"),
        "euler_bernoulli": ("Hz", "the truss's equivalent constants, exact roots (torsion, axial: a uniform rod)"),
        "with_tip_level": ("Hz", "euler_bernoulli with the tip level's half bay of mass added"),
        "with_shear": ("Hz", "with_tip_level with the truss's shear stiffness GA added (torsion, axial: as "
                             "with_tip_level)"),
        "timoshenko": ("Hz", "with_shear with its rotary inertia added: the whole equivalent Timoshenko beam "
                             "(torsion, axial: as with_tip_level)"),
        "truss_plates": ("Hz", "the 3-D truss between rigid plates"),
        "truss": ("Hz", "the 3-D truss joint by joint"),
        "truss_planar": ("Hz", "the truss with its plates held in the x-y plane, the planar study's model "
                               "(bending_y only)"),
        "miss": ("-", "truss / beam_model - 1"),
    },
    "truss_indices.csv": {
        "model": ("", "beam (the scenario's), beam@levels (on truss_bays elements, the units at the truss's "
                      "levels), truss_planar, beam3d@levels (the 3-D beam so meshed), truss_3d (the 3-D truss "
                      "between rigid plates); the 3-D runs from the first y-bending mode (J sums Q over every "
                      "state: it compares only between models of as many coordinates, beam@levels and the trusses)"),
        "f1_locked_hz": ("Hz", "the first natural frequency with the units locked (3-D: the first bending_y mode's)"),
    },
}


def truss_columns(name: str, columns) -> pd.DataFrame:
    """``column, unit, description`` of ``flexdamp truss``'s CSV ``name`` (:data:`TRUSS_COLUMNS`, then the
    results tables' :func:`~.cases.columns_frame`)."""
    return columns_frame(columns, own=TRUSS_COLUMNS.get(name))


def _with_model(scenario: Scenario, model: str) -> Scenario:
    """``scenario`` with ``structure.model = model`` (``"beam"`` or ``"truss"``; its other fields as they are)."""
    raw = scenario.model_dump(by_alias=True, exclude={"actuator_params"})
    raw.update({k: {n: p for n, p in v.items()} for k, v in scenario.actuator_params.items()})
    raw["structure"]["model"] = {"value": model, "source": "user", "note": f"the {model}"}
    return scenario_from_dict(raw)


def _truss_scenario(scenario: Scenario) -> Scenario:
    """``scenario`` with ``structure.model = "truss"`` (its other fields as they are)."""
    return _with_model(scenario, "truss")


def _one(v) -> float:
    return float(v[0] if isinstance(v, list) else v)


def equivalent_table(scenario: Scenario) -> pd.DataFrame:
    """``quantity, unit, beam_model, truss, ratio, note``: the scenario's beam constants beside the truss's."""
    b, s = scenario.beam_params, scenario.structure
    eq = equivalent_beam(ScenarioBuilder(_truss_scenario(scenario)).truss())
    EI = _one(b.EI.value)
    rows = [
        ("EI_y", "N m^2", EI, eq.EI_y, "beam.EI (derived, Sec. 6.2); truss: longeron_EA derived from it"),
        ("EI_z", "N m^2", s.EI_z.value or EI, eq.EI_z, "structure.EI_z (0 = beam.EI)"),
        ("GA_y", "N", np.inf, eq.GA_y, "the beam has none (Euler-Bernoulli: rigid in shear)"),
        ("GA_z", "N", np.inf, eq.GA_z, ""),
        ("GJ", "N m^2", s.GJ.value, eq.GJ, "structure.GJ (assumed: 4.30 Hz torsion); truss: from its diagonals"),
        ("EA", "N", s.EA.value, eq.EA, "structure.EA (assumed 2 EI / R^2)"),
        ("mass_per_length", "kg/m", _one(b.mass_per_length.value), eq.rho, "truss: joint_mass derived to match"),
        ("polar_inertia", "kg m", s.polar_inertia.value, eq.rho_polar, "structure.polar_inertia (assumed rho R^2)"),
        ("rotary_inertia", "kg m", 0.0, eq.rho_rotary, "bending rotary inertia per length: none in the beam"),
    ]
    df = pd.DataFrame(rows, columns=["quantity", "unit", "beam_model", "truss", "note"])
    with np.errstate(divide="ignore", invalid="ignore"):
        df.insert(4, "ratio", df.truss / df.beam_model)
    df.loc[~np.isfinite(df.beam_model) | (df.beam_model == 0), "ratio"] = np.nan
    df.attrs["coupling"] = eq.coupling
    return df


def _clamped_families(M, K) -> dict[str, list[float]]:
    """Frequencies (Hz) of each motion of a clamped :class:`~flexdamp.structure.Beam3D` (``M, K`` without node 0)."""
    from ..structure.frame3d import DOFS, family_of

    out: dict[str, list[float]] = {}
    fam = np.array([family_of(DOFS[i % 6]) for i in range(M.shape[0])])
    for f in ("bending_y", "bending_z", "torsion", "axial"):
        idx = np.nonzero(fam == f)[0]
        out[f] = list(np.sqrt(np.clip(sla.eigh(K[np.ix_(idx, idx)], M[np.ix_(idx, idx)], eigvals_only=True), 0, None))
                      / (2 * np.pi))
    return out


def frequency_table(scenario: Scenario) -> pd.DataFrame:
    """The two models' natural frequencies (Hz) side by side, clamped-free, no actuators.

    Columns: ``motion, mode``; ``beam_model`` (the scenario's planar beam for bending, its
    :class:`~flexdamp.structure.Beam3D` for torsion and axial, ``beam.n_elements`` elements),
    ``beam_converged`` (the same constants on 64 elements), ``euler_bernoulli`` (the truss's constants,
    exact roots), then one effect added at a time: ``with_tip_level`` (the tip level's half bay of mass:
    the truss's mass sits at its levels, each carrying the bay below it), ``with_shear`` (its GA),
    ``timoshenko`` (its rotary inertia: the whole equivalent Timoshenko beam),
    ``truss_plates`` (the truss between rigid plates, 3-D), ``truss`` (joint by joint), ``truss_planar``
    (plates held in the x-y plane: the planar study's model); ``truss / beam_model - 1`` in ``miss``; the
    ``local`` row is the truss's first mode that is mostly its triangles' own stretch.
    """
    ts = _truss_scenario(scenario)
    build, tbuild = ScenarioBuilder(scenario), ScenarioBuilder(ts)
    truss = tbuild.truss()
    eq = equivalent_beam(truss)
    L, h = truss.length, truss.bay_height
    b, s = scenario.beam_params, scenario.structure

    def beam3d(n):
        return Beam3D(b.length.value, _one(b.EI.value), _one(b.mass_per_length.value), s.EA.value, s.GJ.value,
                      s.polar_inertia.value, s.EI_z.value or None, n)

    model = _clamped_families(*(X[6:, 6:] for X in beam3d(b.n_elements.value).free_free_matrices()))
    fine = _clamped_families(*(X[6:, 6:] for X in beam3d(64).free_free_matrices()))
    planar = build.beam().free_free_matrices()
    model["bending_y"] = list(np.sqrt(sla.eigh(planar[1][2:, 2:], planar[0][2:, 2:], eigvals_only=True)) / (2 * np.pi))
    Mr, Kr = truss.rigid_plate_matrices()
    lam_r, vec_r = sla.eigh(Kr, Mr)
    Mc, Kc = truss.clamped_matrices()
    lam, vec = sla.eigh(Kc, Mc)
    cls = classify_modes(truss, vec, Mc)
    # rigid plates: labels from the plate coordinates' shares (the same motions, no local ones)
    T = truss.level_basis(rigid=True)[9:, 6:]
    cls_r = classify_modes(truss, T @ vec_r[:, :60], Mc)
    Mp, Kp = TrussBeam(truss).free_free_matrices()
    f_planar = np.sqrt(sla.eigh(Kp[2:, 2:], Mp[2:, 2:], eigvals_only=True)) / (2 * np.pi)
    f_full, f_rigid = np.sqrt(np.clip(lam, 0, None)) / (2 * np.pi), np.sqrt(np.clip(lam_r, 0, None)) / (2 * np.pi)

    def pick(freqs, labels, motion, j):
        hits = [f for f, (m, _) in zip(freqs, labels) if m == motion]
        return float(hits[j]) if j < len(hits) else np.nan

    eb = bending_cantilever_frequencies(eq.EI_y, eq.rho, L, 3) / (2 * np.pi)
    hz = lambda w: w / (2 * np.pi)  # noqa: E731
    tip = dict(tip_mass=eq.rho * h / 2)  # the tip level: half a bay of mass past the beam's distribution
    end = hz(timoshenko_cantilever_frequencies(eq.EI_y, 1e11, eq.rho, 0.0, L, 3, **tip))
    shear = hz(timoshenko_cantilever_frequencies(eq.EI_y, eq.GA_y, eq.rho, 0.0, L, 3, **tip))
    timo = hz(timoshenko_cantilever_frequencies(eq.EI_y, eq.GA_y, eq.rho, eq.rho_rotary, L, 3,
                                                tip_rotary=eq.rho_rotary * h / 2, **tip))
    rod = lambda k, m, j: (2 * j + 1) * np.pi / (2 * L) * np.sqrt(k / m) / (2 * np.pi)  # noqa: E731

    def rod_end(k, m, j, m_tip):  # clamped rod with a tip mass: tan(b L) b L = m L / m_tip
        from scipy.optimize import brentq

        r = m * L / m_tip
        bl = brentq(lambda x: x * np.tan(x) - r, j * np.pi + 1e-9, j * np.pi + np.pi / 2 - 1e-9)
        return bl / L * np.sqrt(k / m) / (2 * np.pi)

    rows = []
    for motion, count in (("bending_y", 3), ("bending_z", 1), ("torsion", 2), ("axial", 1)):
        for j in range(count):
            if motion.startswith("bending"):
                cells = dict(euler_bernoulli=eb[j], with_tip_level=end[j], with_shear=shear[j], timoshenko=timo[j])
            else:
                k, m = (eq.GJ, eq.rho_polar) if motion == "torsion" else (eq.EA, eq.rho)
                e, t = rod(k, m, j), rod_end(k, m, j, m * h / 2)
                cells = dict(euler_bernoulli=e, with_tip_level=t, with_shear=t, timoshenko=t)
            rows.append(dict(motion=motion, mode=j + 1, beam_model=model[motion][j], beam_converged=fine[motion][j],
                             **cells, truss_plates=pick(f_rigid, cls_r, motion, j), truss=pick(f_full, cls, motion, j),
                             truss_planar=float(f_planar[j]) if motion == "bending_y" else np.nan))
    local = [f for f, (m, _) in zip(f_full, cls) if m == "local"]
    rows.append(dict(motion="local", mode=1, truss=float(local[0]) if local else np.nan))
    df = pd.DataFrame(rows)
    df["miss"] = df.truss / df.beam_model - 1
    return df


def _run_cell(scenario: Scenario, plant, family: str | None) -> dict[str, Any]:
    """The 3-D study's run (:func:`flexdamp.study.spatial._run`) from the first mode of ``family``: J, J_P_abs,
    J_D, energy audit, wall time."""
    from .spatial import _run

    row, _ = _run(scenario, plant, design_controller(scenario, plant), family, 1)
    return {k: row[k] for k in ("J", "J_P_abs", "J_D", "energy_audit", "wall_time")}


def index_table(scenario: Scenario, kinds: tuple[str, ...] = ("proof_mass", "reaction_wheel"),
                three_d: bool = True, progress: Callable[[str, int, int | None], None] | None = None) -> pd.DataFrame:
    """The mode-1 cells of ``kinds`` (the study's units and nodes) on four models (ten time-stepped runs:
    10-25 s on 2 cores).

    ``beam``: the scenario's (the planar study's cells); ``beam@levels``: the same beam on ``truss_bays``
    elements with the units at the truss's levels (the mesh and the placement of the truss, the
    equivalent beam's physics); ``truss_planar``: the truss with plates in the x-y plane; and with
    ``three_d``, the 3-D beam on ``truss_bays`` elements and the 3-D truss between rigid plates carrying the
    same units in the x-y plane (proof masses along y, wheels about z) from the first y-bending mode.
    ``J`` sums ``Q`` over every state, so it compares only between models of as many coordinates
    (``beam@levels`` and the trusses); ``J_D`` and ``J_P_abs`` compare everywhere. ``progress(description,
    done, total)`` after each cell.
    """
    from .parallel import Ticker

    spatial = [k for k in kinds if three_d and k in ("proof_mass", "reaction_wheel")]
    tick = Ticker(progress, 3 * len(kinds) + 2 * len(spatial))
    ts = _truss_scenario(scenario)
    beam = _with_model(scenario, "beam")  # the beam cells on the beam whichever model the scenario chose
    bays = ts.structure.truss_bays.value
    tb = ScenarioBuilder(ts)
    rows = []
    for kind in kinds:
        nodes = next((c.nodes for c in scenario.study.cases if c.actuator == kind and c.nodes), None)
        levels = [tb.structure_node(k) for k in nodes] if nodes else None
        fine = _with_elements(beam, bays)
        for model, sc, nd in (("beam", beam, nodes), ("beam@levels", fine, levels), ("truss_planar", ts, nodes)):
            r = run_case(sc, kind, nd, "mode1")
            f1 = float(r.plant.locked_modes().frequencies_hz[0])
            at = levels if model == "truss_planar" else nd  # the truss takes the beam's nodes to its levels
            rows.append(dict(actuator=kind, model=model, nodes=",".join(map(str, at or [])), f1_locked_hz=f1,
                             **{k: r.row[k] for k in ("J", "J_P_abs", "J_D", "energy_audit", "wall_time")}))
            tick(f"{kind} on {model}")
        if kind in spatial:
            kind3, axis = ("proof_mass_3d", "y") if kind == "proof_mass" else ("reaction_wheel_3d", "z")
            for model, sc, nd in (("beam3d@levels", fine, levels), ("truss_3d", ts, nodes)):
                b = ScenarioBuilder(sc)
                plant = _bending(b.spatial_plant(b.spatial_actuators(kind3, list(nd), axis)))
                fams = np.array(plant.locked_families())
                f1 = float(plant.locked_modes().frequencies_hz[np.nonzero(fams == "bending_y")[0][0]])
                rows.append(dict(actuator=kind, model=model, nodes=",".join(map(str, levels)), f1_locked_hz=f1,
                                 **_run_cell(sc, plant, "bending_y")))
                tick(f"{kind} on {model}")
    return pd.DataFrame(rows)


def _with_elements(scenario: Scenario, n: int) -> Scenario:
    """``scenario`` on ``n`` beam elements, its study nodes given as they are (the caller passes nodes)."""
    raw = scenario.model_dump(by_alias=True, exclude={"actuator_params"})
    raw.update({k: dict(v) for k, v in scenario.actuator_params.items()})
    raw["beam"]["n_elements"] = {"value": n, "source": "user", "note": ""}
    raw["study"]["cases"] = []  # the default cases' nodes are for the scenario's own mesh
    return scenario_from_dict(raw)


def _bending(plant):
    """The 3-D plant on the motions its units reach (:func:`flexdamp.study.spatial` does the same): the x-y
    plane's units reach neither torsion nor axial motion, which do not couple with bending, nor, on a beam,
    the x-z plane; on the truss the chiral bays couple the two planes, and both stay."""
    from .spatial import _reduced

    return _reduced(plant)[0]


def truss_report(scenario: Scenario, indices: pd.DataFrame | None = None) -> str:
    """Markdown of the three tables (``indices`` from :func:`index_table`, if run)."""
    fmt = lambda v: "" if v is None or (isinstance(v, float) and np.isnan(v)) else (  # noqa: E731
        f"{v:.4g}" if isinstance(v, (float, np.floating)) else str(v))

    def md(df: pd.DataFrame) -> list[str]:
        cols = list(df.columns)
        return (["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
                + ["| " + " | ".join(fmt(r[c]) for c in cols) + " |" for r in df.to_dict("records")])

    eq = equivalent_table(scenario)
    lines = ["# The Mini-Mast bar by bar beside the equivalent beam", "",
             "## Beam constants: the scenario's beside the truss's (unit-load cases)", ""] + md(eq)
    lines += ["", f"Largest cross response of the unit-load cases (chirality): {eq.attrs['coupling']:.2g}", "",
              "## Natural frequencies (Hz), clamped-free, no actuators", ""] + md(frequency_table(scenario))
    if indices is not None:
        lines += ["", "## Mode-1 cells on each model", ""] + md(indices.drop(columns=["wall_time"]))
    return "\n".join(lines) + "\n"
