"""The 3-D study on a small scenario: the planar study's runs as a special case (to 1e-9), torsion
reached by wheels only, the spin sweep splitting the bending pair, closed energy audits."""

import numpy as np
import pytest

from flexdamp.scenario import load_scenario
from flexdamp.study.spatial import run_spatial_study


@pytest.fixture(scope="module")
def small():
    cases = [{"actuator": k, "nodes": [1, 2]} for k in ("proof_mass", "reaction_wheel")]
    sc = load_scenario(overrides={"beam": {"n_elements": 2}, "simulation": {"t_max": 0.5, "out_dt": 0.05},
                                  "structure": {"dimensions": 3, "spin_rates": [0.0, 1000.0]},
                                  "study": {"cases": cases}})
    return run_spatial_study(sc)


@pytest.mark.slow
def test_planar_study_is_the_special_case(small):
    worst = small.planar_check[["J_rel_diff", "J_P_abs_rel_diff", "J_D_rel_diff"]].to_numpy().max()
    assert worst < 1e-9


@pytest.mark.slow
def test_who_reaches_torsion_and_audits(small):
    assert small.reached["proof_mass_3d"]["torsion"] is False
    assert small.reached["reaction_wheel_3d"]["torsion"] is True
    t = small.table
    ran = t[t.controllable]
    assert np.all(np.abs(ran.energy_audit) < 1e-8)
    # the peak current as in the planar tables, on every row that ran (none on the rows that could not)
    assert np.all(ran.peak_current > 0) and t[~t.controllable].peak_current.isna().all()
    assert not t[(t.case == "proof_mass_3d") & (t.initial == "torsion_mode1")].controllable.any()


@pytest.mark.slow
def test_spin_splits_the_first_bending_pair_as_a_two_dof_gyroscope(small):
    """The sweep's pair at 1000 rad/s against the two-mode gyroscope built here: the still structure's
    degenerate pair (w0, w0), coupled by h = I2 spin at each x-wheel between its node's two slopes (beta,
    gamma), splits into sqrt(w0^2 + g^2/4) -+ g/2 with g = |phi1' G phi2|. The higher pairs shift each by about
    g_1k^2 / (2 (w_k^2 - w0^2)) (4.5e-4 here, measured 8e-4 on the pair, 1.1e-3 on the split); (g/w0)^2 / 2
    (4e-3) bounds it."""
    from flexdamp.scenario import ScenarioBuilder

    s = small.sweep.set_index("spin_rate")
    assert s.loc[0.0, "splitting_hz"] < 1e-9
    sc = load_scenario(overrides={"beam": {"n_elements": 2}, "structure": {"dimensions": 3}, "study": {"cases": []}})
    build = ScenarioBuilder(sc)
    still = build.spatial_plant(build.spatial_actuators("reaction_wheel_3d", [1, 2], "xyz"))
    modes = still.locked_modes()
    h = sc.actuator_values("reaction_wheel")["wheel_inertia"] * 1000.0
    G = np.zeros((still.n_q, still.n_q))
    for k in (1, 2):  # a wheel about x at each node turns its node's rotation about y into one about z
        b, c = still.index(f"beam.beta{k}"), still.index(f"beam.gamma{k}")
        G[b, c], G[c, b] = h, -h
    w0 = modes.omega[0]
    assert modes.omega[1] == pytest.approx(w0, rel=1e-12)  # the symmetric section's degenerate pair
    g = abs(modes.shapes[:, 0] @ G @ modes.shapes[:, 1])
    pair = (np.sqrt(w0**2 + g**2 / 4) + np.array([-g / 2, g / 2])) / (2 * np.pi)
    tol = 0.5 * (g / w0) ** 2
    assert s.loc[1000.0, "momentum_per_wheel"] == pytest.approx(h)
    assert s.loc[1000.0, ["f_pair_low_hz", "f_pair_high_hz"]].to_numpy() == pytest.approx(pair, rel=tol)
    assert s.loc[1000.0, "splitting_hz"] == pytest.approx(g / (2 * np.pi), rel=tol)


def test_structure_section_is_off_by_default_and_listed_when_on():
    sc = load_scenario()
    assert sc.structure.dimensions.value == 2
    assert not any(p.startswith("structure.") for p in sc.provenance().parameter)
    on = load_scenario(overrides={"structure": {"dimensions": 3}})
    prov = on.provenance().set_index("parameter")
    assert prov.loc["structure.GJ", "source"] == "assumed"
    assert "4.2-4.4" in prov.loc["structure.GJ", "note"]


@pytest.mark.slow
def test_the_truss_bays_reach_every_motion_and_sit_beside_their_planar_siblings(small):
    for case in ("spatial_truss", "spatial_truss_proof_mass"):
        assert small.reached[case] == {"bending_y": True, "bending_z": True, "torsion": True, "axial": True}
    t = small.table
    bays = t[t.case.isin(["spatial_truss", "spatial_truss_proof_mass"])]
    assert len(bays) == 8 and bays.controllable.all()
    assert np.all(np.abs(bays.energy_audit) < 1e-9)
    b = small.bay_check.set_index("spatial")
    assert list(b.planar) == ["planar_truss", "planar_truss_proof_mass"]
    # 3-D / planar of each index, row by row (named X_vs_planar; *_ratio is table1.csv's ours / Table 1): the
    # columns' definition; that a bay in the plane with massless links is its planar sibling is physics tested
    # on the plants (tests/plant/test_spatial_truss_plant.py)
    assert not {"J_ratio", "J_P_abs_ratio", "J_D_ratio"} & set(b.columns)
    for k in ("J", "J_P_abs", "J_D"):
        np.testing.assert_allclose(b[f"{k}_vs_planar"], b[f"{k}_3d"] / b[f"{k}_planar"], rtol=1e-12)
    assert np.all(np.isfinite(b[["J_vs_planar", "J_P_abs_vs_planar", "J_D_vs_planar"]].to_numpy()))
    # the bays' runs report their links' peak stroke (m), the other cases have no links
    assert np.all(bays.peak_link_stroke > 0) and t[~t.case.isin(bays.case) & t.controllable].peak_link_stroke.isna().all()
    assert np.all(b.peak_link_stroke_planar > 0) and np.all(b.peak_link_stroke_3d > 0)
    torsion = next(f for f in small.findings if f["claim"] == "which actuators control torsion at all")
    assert "spatial_truss: yes" in torsion["result"] and "proof_mass_3d: no" in torsion["result"]


@pytest.mark.slow
@pytest.mark.parametrize("planar, kind, axis", [("proof_mass", "proof_mass_3d", "y"),
                                                ("reaction_wheel", "reaction_wheel_3d", "z")])
def test_planar_table1_rows_are_the_3d_model_in_one_plane(planar, kind, axis):
    # every planar Table 1 row of the inertial actuators (modes 1-3 and all), on the study's
    # 4-element beam, from 3-D runs of the same units in the x-y plane (the y-bending family)
    from flexdamp.scenario import ScenarioBuilder
    from flexdamp.study.cases import design_controller, run_case
    from flexdamp.study.spatial import _case_plant, _run

    sc = load_scenario()
    plant, _ = _case_plant(ScenarioBuilder(sc), kind, axis, 0.0)
    design = design_controller(sc, plant)
    for initial, modes in (("mode1", 1), ("mode2", 2), ("mode3", 3), ("all", "all")):
        ours = run_case(sc, planar, None, initial).row
        row, res = _run(sc, plant, design, "bending_y", modes)
        assert row["E0"] == pytest.approx(ours["E0"], rel=1e-12), initial
        for k in ("J", "J_P_abs", "J_D"):
            assert row[k] == pytest.approx(ours[k], rel=1e-9), (initial, k)
