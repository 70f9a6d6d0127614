"""Calibration against independent truth: modal superposition against direct Lyapunov runs,
the fit recovering constants from synthetic Table 1 numbers made by flexdamp, the J_D bound
against simulated runs, and the shipped fitted scenario."""

import math

import numpy as np
import pytest
from threadpoolctl import threadpool_limits

from flexdamp.metrics import lyapunov_indices
from flexdamp.plant import modal_initial_state
from flexdamp.scenario import load_scenario
from flexdamp.study.bounds import jd_lower_bound
from flexdamp.study.calibrate import (PARAMS, Model, Reading, calibrate, cell_table, figure_of_merit, lyapunov_cells,
                                      table1_like)
from flexdamp.study.cases import prepare, run_case
from flexdamp.study.consistency import psd_sum_range, superposition, text_vs_table
from flexdamp.study.grams import beam_energy_matrix, modal_grams


@pytest.fixture(autouse=True)
def _one_thread():
    with threadpool_limits(limits=1, user_api="blas"):
        yield


def _design(kind, nodes=None, overrides=None):
    sc = load_scenario(None, overrides)
    plant, design = prepare(sc, kind, nodes)
    n, m = plant.n_states, plant.n_motors
    return sc, plant, design, 1e4 * np.eye(n), np.eye(m)


@pytest.mark.parametrize("kind", ["proof_mass", "planar_truss"])
def test_modal_grams_superpose_to_direct_lyapunov(kind):
    sc, plant, design, Q, R = _design(kind, [2, 3, 4] if kind == "proof_mass" else None)
    g = modal_grams(plant, design.K, Q, R, energy=20.0)
    x_all = modal_initial_state(plant, "all", energy=20.0)
    direct = lyapunov_indices(plant, design.K, x_all, Q, R)
    for idx in ("J", "J_D", "J_R"):
        assert g.combined(idx) == pytest.approx(direct[idx], rel=1e-8)
    # the cross terms are what the sum of the single-mode values misses
    singles = sum(lyapunov_indices(plant, design.K, modal_initial_state(plant, k, energy=20.0), Q, R)["J_D"]
                  for k in range(1, g.n_modes + 1))
    assert g.combined("J_D") - singles == pytest.approx(g.cross("J_D"), rel=1e-6, abs=1e-9 * singles)
    x2 = modal_initial_state(plant, 2, energy=100.0)
    assert g.single("J", 2, 100.0) == pytest.approx(lyapunov_indices(plant, design.K, x2, Q, R)["J"], rel=1e-8)
    # beam-only J_D: below the total, and its form is the beam's energy
    assert 0 < g.combined("J_D_beam") <= g.combined("J_D") * (1 + 1e-12)
    W = beam_energy_matrix(plant)
    assert x_all @ W @ x_all == pytest.approx(plant.energy(x_all), rel=1e-9)  # at rest: strain energy only


def test_the_model_moves_the_constants_it_names():
    """The fit's cells at values away from the defaults (rho, R_a and the truss's d) against unsaturated exact
    runs of a scenario this test builds itself from the constants' own keys (a constant routed to the wrong
    parameter fails here, whatever a fit on the model's own synthetic numbers recovers)."""
    values = {"rho": 12.0, "R_a": 6.0, "d": 0.5}
    cells = Model(tuple(values)).cells(values).set_index(["actuator", "initial"])
    sc = load_scenario(None, {"beam": {"mass_per_length": 12.0}, "motor": {"R_a": 6.0},
                              "planar_truss": {"d": 0.5}, "planar_truss_proof_mass": {"d": 0.5}})
    default = Model(tuple(values)).cells({}).set_index(["actuator", "initial"])
    for (kind, initial), row in cells.iterrows():
        run = run_case(sc, kind, None, initial, V_max=math.inf).result.indices
        for name, ours in (("J", row["J"]), ("J_P_net", row["J_P_net"]), ("J_D", row["J_D"])):
            assert ours == pytest.approx(getattr(run, name), rel=1e-7), (kind, initial, name)
        assert abs(row["J_D"] / default.loc[(kind, initial), "J_D"] - 1) > 1e-3  # the values do move the cell


def test_psd_sum_range_against_random_vectors():
    rng = np.random.default_rng(1)
    norms = np.array([3.0, 1.0, 0.5])
    lo, hi = psd_sum_range(norms ** 2)
    for _ in range(2000):
        v = rng.normal(size=(3, 3))
        v = v / np.linalg.norm(v, axis=1)[:, None] * norms[:, None]
        s = float(np.sum(v.sum(axis=0) ** 2))
        assert lo * (1 - 1e-12) <= s <= hi * (1 + 1e-12)
    assert lo == pytest.approx((3.0 - 1.5) ** 2) and hi == pytest.approx(4.5 ** 2)


def test_superposition_of_model_numbers_is_exact():
    # Table 1 replaced by the model's own numbers: the implied 'all' must equal it
    m = Model(("rho", "R_a"))
    g = m.grams({})
    table = table1_like(lyapunov_cells(g, 100.0), Reading(), saturated=False)
    sup = superposition(g, table=table)
    for r in sup[sup["index"] != "J_R"].to_dict("records"):
        assert r["ratio"] == pytest.approx(1.0, rel=1e-8)
        assert r["possible"]


def test_text_vs_table_flags_higher_modes():
    res = {f["id"]: f["holds_on_table1"] for f in text_vs_table()}
    assert res["higher_modes_better"] is False  # the truss rows are not decreasing mode 1 -> 2


def test_readings_and_params_are_checked():
    with pytest.raises(ValueError, match="reading.J_P"):
        Reading(J_P="drawn")
    with pytest.raises(ValueError, match="params"):
        Model(("nope",))
    p = PARAMS["rho"]
    assert p.value(p.unit_coord(17.0)) == pytest.approx(17.0)


@pytest.mark.slow
def test_fit_recovers_known_constants_from_synthetic_table():
    truth = {"rho": 12.0, "R_a": 6.0}
    m = Model(("rho", "R_a"))
    syn = table1_like(m.cells(truth), Reading(), saturated=False)
    cal = calibrate(("rho", "R_a"), Reading(), model=m, target=syn, confirm=False, n_starts=0)
    assert cal.values["rho"] == pytest.approx(truth["rho"], rel=1e-3)
    assert cal.values["R_a"] == pytest.approx(truth["R_a"], rel=1e-3)
    assert cal.fom["overall"] < 1e-4
    assert not cal.identifiability["degenerate"]
    # and the reading switch: synthetic numbers made WITHOUT the 1/2 are fitted best by that reading
    syn2 = table1_like(m.cells(truth), Reading(J_half=False), saturated=False)
    c_half = calibrate(("rho", "R_a"), Reading(), model=m, target=syn2, confirm=False, n_starts=0)
    c_full = calibrate(("rho", "R_a"), Reading(J_half=False), model=m, target=syn2, confirm=False, n_starts=0)
    assert c_full.fom["overall"] < 1e-4 < c_half.fom["overall"]


def _check_bound(sc, kind, initial, row, plant):
    mode = "all" if initial == "all" else int(initial[-1])
    b = jd_lower_bound(plant, mode, sc.initial_energy(initial))
    assert b["bound"] > 0 and b["bound_strict"] == pytest.approx(2 / np.pi * b["bound"], rel=1e-12)
    assert row["J_D"] >= b["bound"], (kind, initial, row["J_D"], b["bound"])
    return row["J_D"] / b["bound"]


@pytest.mark.slow
@pytest.mark.parametrize("overrides", [{"motor": {"V_max": 20.0}},  # the default: the next test
                                       {"motor": {"V_max": 20.0, "R_a": 20.0}, "beam": {"mass_per_length": 3.0}},
                                       {"motor": {"V_max": 300.0}, "beam": {"mass_per_length": 45.0}}])
def test_every_inertial_run_respects_the_jd_bound(overrides):
    """Saturated LQR runs, single-mode and all-mode, at the ends of the plausible ranges of V_max, R_a,
    rho (V_max 20 V: the most saturated, about 5 min of this test's 6.5 under load)."""
    sc = load_scenario(None, overrides)
    for kind in ("proof_mass", "reaction_wheel"):
        prepared = prepare(sc, kind, [2, 3, 4])
        for initial in ("mode1", "mode2", "mode3", "all"):
            row = run_case(sc, kind, [2, 3, 4], initial, prepared=prepared).row
            _check_bound(sc, kind, initial, row, prepared[0])


@pytest.mark.slow
def test_every_inertial_run_of_the_default_study_respects_the_jd_bound():
    """The default study's 16 inertial runs, LQR and energy LQR (nearly bang-bang on the motor
    speed, so the closest to the bound: the wheel's mode-1 energy-LQR run sits within a few % of it)."""
    sc = load_scenario(None)
    margins = {}
    for controller in ("lqr", "energy_lqr"):
        for kind in ("proof_mass", "reaction_wheel"):
            prepared = prepare(sc, kind, [2, 3, 4], controller=controller)
            for initial in ("mode1", "mode2", "mode3", "all"):
                row = run_case(sc, kind, [2, 3, 4], initial, prepared=prepared, controller=controller).row
                margins[(controller, kind, initial)] = _check_bound(sc, kind, initial, row, prepared[0])
    # the bound is not vacuous: the most saturated run comes within a factor 1.1 of it
    assert min(margins.values()) < 1.1, margins
    assert min(v for (_, _, initial), v in margins.items() if initial == "all") < 3, margins  # 2.4 measured


def test_all_mode_bound_sums_the_modes_single_bounds():
    """The all-mode bound is the sum of each mode's single-mode bound at its own share of the
    energy, up to the lag (whose acceleration is the mix's): an independent evaluation mode by mode."""
    from flexdamp.scenario.build import ScenarioBuilder

    plant = ScenarioBuilder(load_scenario(None, {"motor": {"R_a": 1e-9}})).plant("proof_mass", [2, 3, 4])  # no lag
    b = jd_lower_bound(plant, "all", 20.0)
    singles = [jd_lower_bound(plant, j, 20.0)["bound"] for j in range(1, len(b["c_modes"]) + 1)]
    assert b["bound"] == pytest.approx(sum(singles), rel=1e-9)
    assert b["bound_modes"] == pytest.approx(singles, rel=1e-9)
    # mode 1 at 20 J carries most of it; scaling E0 scales the bound as E0^1.5
    assert jd_lower_bound(plant, "all", 80.0)["bound"] == pytest.approx(8 * b["bound"], rel=1e-9)
    with pytest.raises(ValueError, match="mode"):
        jd_lower_bound(plant, 9, 20.0)


def test_mode_energy_with_moving_momentum_decays_as_derived():
    """The derivation's exact identity dE~_j/dt = -W_j^2 a_j (m_j . x') and E >= sum_j E~_j, checked
    on a random state and its acceleration from the plant's own equations of motion."""
    from flexdamp.study.bounds import _flexible_modes, velocity_authority

    _, plant, design, _, _ = _design("reaction_wheel", [2, 3, 4])
    W, phi = _flexible_modes(plant)
    rng = np.random.default_rng(1)
    n = plant.n_q
    q, v = rng.standard_normal(n), rng.standard_normal(n)
    V = rng.uniform(-100, 100, plant.n_motors)
    acc = np.linalg.solve(plant.M, plant.F @ V - plant.C @ v - plant.K @ q)
    y = np.asarray(plant.beam_coordinates)
    xs = [a["q"] for a in velocity_authority(plant)]
    Py = np.zeros((n, n))
    Py[y, y] = 1.0
    a, da, dda = (phi.T @ plant.M @ Py @ z for z in (q, v, acc))
    m = plant.M[xs] @ phi                              # (actuators, modes)
    mx, mxd = m.T @ v[xs], m.T @ acc[xs]
    Et = 0.5 * (da + mx) ** 2 + 0.5 * W ** 2 * a ** 2
    dEt = (da + mx) * (dda + mxd) + W ** 2 * a * da    # d/dt of E~ by the chain rule
    assert dEt == pytest.approx(-W ** 2 * a * mx, rel=1e-8, abs=1e-8 * np.abs(dEt).max())
    E = 0.5 * v @ plant.M @ v + 0.5 * q @ plant.K @ q
    assert E >= Et.sum() * (1 - 1e-12)


def test_bound_scales_with_velocity_authority():
    _, p100, _, _, _ = _design("proof_mass", [2, 3, 4])
    _, p50, _, _, _ = _design("proof_mass", [2, 3, 4], {"motor": {"V_max": 50.0}})
    b100, b50 = jd_lower_bound(p100, 1, 100.0), jd_lower_bound(p50, 1, 100.0)
    assert b50["bound"] == pytest.approx(2 * b100["bound"], rel=0.05)  # c ~ V_max up to the small lag term


def test_shipped_fitted_scenario_loads_by_name():
    sc = load_scenario("study-fitted")
    prov = sc.provenance().set_index("parameter")
    fitted = prov[prov["source"] == "fitted"]
    assert len(fitted) >= 1
    assert sc.beam_params.mass_per_length.source == "fitted"
    assert load_scenario().beam_params.mass_per_length.source == "assumed"


def test_shipped_fitted_scenario_is_the_shipped_record():
    """study-fitted.toml holds the shipped record's fitted constants (to its 6 digits), each
    labelled fitted with the fit's saturated RMS, and the record's tables use the project's names."""
    from flexdamp.study.calibration_record import shipped_calibration

    rec = shipped_calibration()
    sc = load_scenario("study-fitted")
    fom = rec["main"]["figure_of_merit"]["fitted_saturated"]["fitted"]["overall"]
    got = {"rho": sc.beam_params.mass_per_length, "R_a": sc.motor_params.R_a}
    assert set(rec["main"]["fitted"]) == set(got)
    for name, p in got.items():
        assert p.value == pytest.approx(rec["main"]["fitted"][name]["value"], rel=1e-5), name
        assert p.source == "fitted" and f"RMS of log10(ours/Table 1) {fom:.3f} (saturated)" in p.note
    assert {c["ours_index"] for c in rec["main"]["saturated"]} == {"J", "J_P_abs", "J_D"}
    assert set(rec["main"]["figure_of_merit"]["fitted"]["per_index"]) == {"J", "J_P_net_mag", "J_D"}
    assert {b["initial"] for b in rec["bounds"]} == {"mode1", "mode2", "mode3", "all"}


def test_cell_table_against_table1():
    m = Model(("rho",))
    c = cell_table(m.cells({}), Reading(), saturated=False)
    assert len(c) == 48 and set(c["index"]) == {"J", "J_P", "J_D"}
    assert np.allclose(c["ratio"], c["ours"] / c["study"])
    # which of ours each Table 1 column is compared with, by its own name
    assert set(c["ours_index"]) == {"J", "J_P_net_mag", "J_D"}
    r = Reading(J_half=False, J_P="abs", J_D="beam")
    assert r.ours(saturated=True) == {"J": "J_full", "J_P": "J_P_abs", "J_D": "J_D_beam"}
    assert r.ours(saturated=False)["J_P"] == "J_P_net_mag"  # the absolute value is not a quadratic form
    c2 = cell_table(m.cells({}), r, saturated=False)
    assert np.allclose(c2.loc[c2["index"] == "J", "ours"], 2 * c.loc[c["index"] == "J", "ours"])
    assert set(figure_of_merit(c2)["per_index"]) == {"J_full", "J_P_net_mag", "J_D_beam"}


@pytest.mark.slow
def test_cli_calibrate_writes_outputs_and_report_section(tmp_path):
    import json

    from flexdamp.cli import main

    out = tmp_path / "cal"
    rc = main(["calibrate", "-p", "rho", "--starts", "0", "--no-readings", "--no-confirm", "--downweight", "1",
               "--jp", "J_P_net", "-q", "-o", str(out)])
    assert rc == 0
    rec = json.loads((out / "calibration.json").read_text())
    # --jp names the variants as place --jp does; the record's reading and command line say the same
    assert rec["main"]["reading"]["J_P"] == "net" and "--jp J_P_net" in rec["provenance"]["command"]
    assert rec["main"]["fitted"]["rho"]["source"] == "fitted"
    assert (out / "calibration_cells.csv").exists() and (out / "study-fitted.toml").exists()
    assert load_scenario(out / "study-fitted.toml").beam_params.mass_per_length.source == "fitted"
    from flexdamp.study.calibration_run import report_blocks

    blocks = report_blocks(rec)
    assert blocks[0] == ("h", 2, "Why our numbers differ from Table 1")
    assert main(["calibrate", "-p", "nope", "-o", str(out)]) == 2


def test_shipped_calibration_record_has_provenance_and_a_section():
    from flexdamp import __version__
    from flexdamp.study.calibration_record import report_blocks, shipped_calibration

    rec = shipped_calibration()
    assert rec is not None and rec["source"] == "shipped"
    prov = rec["provenance"]
    assert prov["command"].startswith("flexdamp calibrate") and prov["args"][0] == "calibrate"
    assert prov["flexdamp_version"] == __version__ and prov["created"].endswith("Z")
    blocks = report_blocks(rec)
    assert blocks[0] == ("h", 2, "Why our numbers differ from Table 1")
    assert prov["command"] in blocks[1][1] and "--calibration none" in blocks[1][1]


def test_calibration_section_says_where_the_fitted_constants_sit_against_their_anchors():
    """The fitted rho's bare first bending frequency, said in the report, is the finite-element beam's at that
    rho (a second method: 60 elements, EI and length held); a fitted value inside its anchor is not called
    outside, and without the study's beam no frequency is claimed."""
    import copy

    from flexdamp.study.calibration_record import report_blocks, shipped_calibration
    from flexdamp.structure import Beam, normal_modes

    rec = shipped_calibration()
    sc = load_scenario()
    bp = sc.beam_params
    beam = (bp.EI.value, bp.length.value, bp.mass_per_length.value)
    blocks = report_blocks(rec, beam=beam)
    table = next(b for b in blocks if b[0] == "table" and b[1][-1] == "against its default's anchor")
    cells = {r[0]: r[-1] for r in table[2]}
    rho = rec["main"]["fitted"]["rho"]["value"]
    M, K = Beam(bp.length.value, bp.EI.value, rho, 60).free_free_matrices()
    f1 = normal_modes(M[2:, 2:], K[2:, 2:]).omega[0] / (2 * math.pi)
    assert f"bare first bending frequency {f1:.3g} Hz" in cells["rho"] and cells["rho"].endswith("outside")
    assert not 0.8 <= f1 <= 0.9 and not 1.0 <= rec["main"]["fitted"]["R_a"]["value"] <= 5.0  # the shipped fit
    said = next(b[1] for b in blocks if b[0] == "p" and b[1].startswith("Outside the anchors"))
    assert f"puts the bare first bending frequency at {f1:.3g} Hz" in said and "R_a = 7.24 Ohm, above the 1-5 Ohm" in said
    inside = copy.deepcopy(rec)
    inside["main"]["fitted"]["R_a"]["value"] = 3.0
    inside["main"]["fitted"]["rho"]["value"] = 34.0  # 0.864 Hz
    blocks = report_blocks(inside, beam=beam)
    assert not any(b[0] == "p" and b[1].startswith("Outside the anchors") for b in blocks)
    cells = {r[0]: r[-1] for r in next(b for b in blocks if b[0] == "table" and b[1][-1].startswith("against"))[2]}
    assert cells["R_a"].endswith("inside") and cells["rho"].endswith("inside")
    no_beam = {r[0]: r[-1] for r in next(b for b in report_blocks(rec) if b[0] == "table"
                                         and b[1][-1].startswith("against"))[2]}
    assert no_beam["rho"] == "-" and no_beam["R_a"].endswith("outside")


def _record_numbers(rec):
    m = rec["main"]
    fom = m["figure_of_merit"]
    out = {f"fitted.{n}": f["value"] for n, f in m["fitted"].items()}
    out["fom.fitted"] = fom["fitted"]["overall"]
    out["fom.default"] = fom["default"]["overall"]
    if fom.get("fitted_saturated"):
        out["fom.saturated.fitted"] = fom["fitted_saturated"]["fitted"]["overall"]
        out["fom.saturated.default"] = fom["fitted_saturated"]["default"]["overall"]
    for r in rec["reading_switches"]:
        for k in ("fom_unsaturated", "fom_saturated"):
            if r.get(k) is not None and r[k] == r[k]:
                out[f"switch.{r['key']}.{k}"] = r[k]
    return out


@pytest.mark.slow
def test_shipped_calibration_record_is_reproduced(tmp_path):
    """Re-run the shipped record's own command: its fitted constants and figures of merit must
    agree to 1e-4 relative, so the shipped numbers cannot silently rot (the optimiser's stopping
    point moves by ~1e-5 with BLAS rounding; the constants are identified only to x/1.25-1.46)."""
    import json
    import os
    import subprocess
    import sys

    from flexdamp.study.calibration_record import shipped_calibration

    shipped = shipped_calibration()
    out = tmp_path / "cal"
    subprocess.run([sys.executable, "-m", "flexdamp", *shipped["provenance"]["args"], "-q", "-o", str(out)],
                   check=True, env={**os.environ})
    new = json.loads((out / "calibration.json").read_text(encoding="utf-8"))
    assert new["provenance"]["args"] == shipped["provenance"]["args"]
    a, b = _record_numbers(shipped), _record_numbers(new)
    assert a.keys() == b.keys()
    for k in a:
        assert b[k] == pytest.approx(a[k], rel=1e-4), k


def test_profile_has_its_minimum_at_the_truth_of_a_synthetic_table(tmp_path):
    from flexdamp.study.calib_profile import profile_figure, profile_scan

    truth = {"rho": 12.0}
    m = Model(("rho",))
    syn = table1_like(m.cells(truth), Reading(), saturated=False)
    prof = profile_scan(m, truth, Reading(), points=3, target=syn)
    assert list(prof["parameter"].unique()) == ["rho"] and len(prof) == 4  # 3 points and the optimum
    best = prof.loc[prof["rms"].idxmin()]
    assert best["at_optimum"] and best["value"] == pytest.approx(12.0) and best["rms"] < 1e-9
    assert (prof["rms"].iloc[[0, -1]] > 0.1).all()  # the range's ends (3 and 45 kg/m) are far from the truth
    assert profile_figure(tmp_path / "p.png", prof, {"rho": 34.3}).stat().st_size > 10_000


@pytest.mark.slow
def test_profile_refits_the_others_back_to_the_truth():
    from flexdamp.study.calib_profile import profile_scan

    truth = {"rho": 12.0, "R_a": 6.0}
    m = Model(("rho", "R_a"))
    syn = table1_like(m.cells(truth), Reading(), saturated=False)
    prof = profile_scan(m, truth, Reading(), points=3, target=syn, priors=False)
    for name in ("rho", "R_a"):
        d = prof[prof["parameter"] == name]
        at = d[d["at_optimum"]].iloc[0]
        assert at["rms"] < 1e-6
        other = "R_a" if name == "rho" else "rho"
        assert at[f"refit_{other}"] == pytest.approx(truth[other], rel=1e-3)
        # held away from the truth, the refit cannot make the table agree: the profile rises
        assert (d.loc[~d["at_optimum"], "rms"] > 10 * at["rms"]).all()


def test_fitted_scenario_report_says_which_findings_hold():
    """On a fitted scenario the report names the findings that hold under it: here ours are
    Table 1 itself, so they must be exactly the ones consistency.text_vs_table finds true."""
    from flexdamp.study.findings import findings
    from flexdamp.study.reference import table1
    from flexdamp.study.report import fitted_sentence

    res = {"scenario": {"parameters": [{"parameter": "beam.mass_per_length", "value": "18.9357", "unit": "kg/m",
                                        "source": "fitted"}]},
           "findings": findings(table1(), table1(), "J_P")}
    text = fitted_sentence(res)
    truth = {t["id"]: t["holds_on_table1"] for t in text_vs_table()}
    held = [k for k, v in truth.items() if v]
    assert f"{len(held)} of {len(truth)} findings hold" in text and f"({', '.join(held)})" in text
    assert f"agree with Table 1's own verdict on {len(truth)} of {len(truth)}" in text
    assert "beam.mass_per_length = 18.9357 kg/m" in text
    res["scenario"]["parameters"][0]["source"] = "assumed"
    assert fitted_sentence(res) is None  # the default scenario: no sentence, its report unchanged


def test_calibration_section_sets_the_fitted_findings_beside_ours():
    from flexdamp.study.calibration_record import findings_blocks
    from flexdamp.study.findings import findings
    from flexdamp.study.reference import table1

    fit = findings(table1(), table1(), "J_P")
    rec = {"main": {"findings": fit, "findings_jp": "J_P_net_mag"}}
    ours = [dict(f, ours=dict(f["ours"], holds=not f["ours"]["holds"])) if f["id"] == "higher_modes_better" else f
            for f in fit]
    (p, text), (t, hdr, rows) = findings_blocks(rec, ours, "J_P_net_mag")
    assert hdr[1] == "ours, this study's constants" and len(rows) == len(fit)
    assert "flips: " in text and text.count(";") == 0  # exactly one finding flipped
    assert len(findings_blocks(rec, ours, "J_P_abs")[1][1]) == 3  # judged on another J_P: no side-by-side column
    assert findings_blocks({"main": {}}, ours, "J_P_net_mag") == []


def test_a_readings_row_of_unsaturated_runs_names_the_j_p_it_compared():
    """The unsaturated search compares |J_P_net| under either J_P reading (no closed form of J_P_abs): its rows
    of the report's readings table say so; the rows of saturated runs keep their reading's name."""
    from flexdamp.study.calib_readings import READINGS, Reading
    from flexdamp.study.calibration_record import reading_row_label as _reading_row

    for r in READINGS:
        assert Reading.from_key(r.key) == r
        ours = r.ours(saturated=False)["J_P"]
        assert ours == "J_P_net_mag" and "absolute" not in r.compared_label(False)
        assert r.compared_label(True) == r.label
    row = {"reading": "J with 1/2, J_P absolute, J_D over total energy", "key": "Jhalf-JPabs-JDtotal"}
    assert _reading_row(row) == "J with 1/2, J_P as |J_P_net| (unsaturated), J_D over total energy"
    sat = {"reading": "... -> J_P absolute (saturated runs at the optimum)", "key": "Jhalf-JPabs-JDtotal|sat|JPabs"}
    assert _reading_row(sat) == sat["reading"]
