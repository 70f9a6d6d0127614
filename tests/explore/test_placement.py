"""Placement search: exhaustive = brute force, heuristic, Pareto front."""

import itertools

import numpy as np
import pytest

from flexdamp.control import lqr
from flexdamp.metrics import lyapunov_indices
from flexdamp.plant import assemble
from flexdamp.simulate import modal_initial_state
from flexdamp.study import load_scenario
from flexdamp.explore.placement import ActuatorFactory, PlacementProblem, pareto_front, place


@pytest.fixture(scope="module")
def setup():
    sc = load_scenario(None, {"beam": {"n_elements": 4}})
    fac = ActuatorFactory("proof_mass", sc.motor(), tuple(sorted(sc.actuator_values("proof_mass").items())))
    return sc, fac


def test_exhaustive_equals_brute_force(setup):
    sc, fac = setup
    beam = sc.beam()
    prob = PlacementProblem(beam, fac, 2, (1, 2, 3, 4), initial="all")
    table, method = place(prob, rank_by="J_D")
    assert method.startswith("exhaustive") and len(table) == 6
    brute = {}
    for nodes in itertools.combinations((1, 2, 3, 4), 2):
        plant = assemble(beam, [fac(k) for k in nodes])
        d = lqr(plant.A, plant.B, 1e4, 1.0)
        x0 = modal_initial_state(plant, "all")
        brute[nodes] = lyapunov_indices(plant, d.K, x0, d.Q, d.R)
    # two Riccati solvers (design_fast, SciPy's) each leave a relative residual near 1e-5 on this
    # stiff plant: their gains differ at that level, which moves J_D by ~1e-7 and J (stationary
    # in the gain) by ~1e-11
    for _, r in table.iterrows():
        b = brute[r["nodes"]]
        assert r["J"] == pytest.approx(b["J"], rel=1e-9)
        assert r["J_D"] == pytest.approx(b["J_D"], rel=1e-6)
        assert r["J_P_net"] == pytest.approx(b["J_P"], rel=1e-5)
        assert r["J_R"] == pytest.approx(b["J_R"], rel=1e-5)
    assert table.iloc[0]["nodes"] == min(brute, key=lambda k: brute[k]["J_D"])
    assert list(table["J_D"]) == sorted(table["J_D"])


def test_progress_once_per_placement(setup):
    sc, fac = setup
    calls = []
    table, _ = place(PlacementProblem(sc.beam(), fac, 2, (1, 2, 3, 4)), progress=lambda *a: calls.append(a))
    assert [(done, total) for _, done, total in calls] == [(i, 6) for i in range(0, 7)]  # 0: the start
    assert sorted(what for what, _, _ in calls[1:]) == sorted(f"nodes {a},{b}" for a, b in table["nodes"])


def test_weighted_ranking(setup):
    sc, fac = setup
    prob = PlacementProblem(sc.beam(), fac, 1, (1, 2, 3, 4))
    table, _ = place(prob, weights={"J_D": 1.0, "J_R": 10.0})
    assert np.allclose(table["score"], table["J_D"] + 10 * table["J_R"])
    assert list(table["score"]) == sorted(table["score"])


def test_heuristic_at_least_greedy_and_local(setup):
    sc, fac = setup
    sc8 = load_scenario(None, {"beam": {"n_elements": 8}, "study": {"cases": []}})
    prob = PlacementProblem(sc8.beam(), fac, 3, tuple(range(1, 9)))
    calls = []
    table, method = place(prob, rank_by="J_D", exhaustive_limit=10, progress=lambda *a: calls.append(a))
    assert "local optimum" in method and "greedy start" in method
    assert [c[1:] for c in calls] == [(i, None) for i in range(0, len(table) + 1)]  # the count is not known ahead
    greedy = table.attrs["greedy_start"]
    best = table.iloc[0]
    by_nodes = table.set_index("nodes")
    assert best["J_D"] <= by_nodes.loc[[greedy], "J_D"].iloc[0]
    # local optimum: no single move among the evaluated neighbours improves
    for a in best["nodes"]:
        for b in range(1, 9):
            if b in best["nodes"]:
                continue
            nb = tuple(sorted(set(best["nodes"]) - {a} | {b}))
            assert by_nodes.loc[[nb], "J_D"].iloc[0] >= best["J_D"]
    assert len(table) < 56  # fewer than all C(8,3)


def test_pareto_front_non_dominated(setup):
    sc, fac = setup
    prob = PlacementProblem(load_scenario(None, {"beam": {"n_elements": 6}, "study": {"cases": []}}).beam(),
                            fac, 2, tuple(range(1, 7)))
    table, _ = place(prob)
    front = pareto_front(table, "J_P_net", "J_D")
    pts = table[["J_P_net", "J_D"]].to_numpy()

    def dominated(i):
        return any((pts[j] <= pts[i]).all() and (pts[j] < pts[i]).any() for j in range(len(pts)) if j != i)

    brute = {i for i in range(len(pts)) if not dominated(i)}
    assert set(front.index) == brute


def test_truss_anywhere_and_tip_truss(setup):
    sc, _ = setup
    for kind, nodes in (("planar_truss", (0, 1, 2, 3)), ("planar_truss_proof_mass", (1, 2, 3, 4))):
        fac = ActuatorFactory(kind, sc.motor(), tuple(sorted(sc.actuator_values(kind).items())))
        table, _ = place(PlacementProblem(sc.beam(), fac, 1, nodes))
        assert len(table) == 4 and (table["error"] == "").all()


def test_rank_by_J_P_is_table1s_variant_and_says_so(setup):
    from flexdamp.explore.placement import DEFAULT_JP
    from flexdamp.study.reference import TABLE1_JP_COLUMN

    sc, fac = setup
    prob = PlacementProblem(sc.beam(), fac, 1, (2, 3, 4), initial="mode1")
    table, _ = place(prob, rank_by="J_P")
    assert DEFAULT_JP == TABLE1_JP_COLUMN == "J_P_abs"
    assert list(table["J_P_abs"]) == sorted(table["J_P_abs"]) and (table["J_P_abs"] > 0).all()
    assert table.attrs["ranked_by"].startswith("J_P_abs, minimised, of the unsaturated loop")
    net, _ = place(prob, rank_by="J_P", jp="J_P_net")
    assert "J_P_abs" not in net and list(net["J_P_net"]) == sorted(net["J_P_net"])
    # J_P_abs >= |J_P_net|: the absolute energy bounds the net one
    both = table[["nodes", "J_P_abs", "J_P_net"]].merge(net[["nodes", "J_P_net"]], on="nodes", suffixes=("", "_n"))
    assert (both["J_P_abs"] >= both["J_P_net_n"].abs() * (1 - 1e-6)).all()


def test_saturated_rerun_of_a_placement(setup):
    sc, fac = setup
    prob = PlacementProblem(sc.beam(), fac, 1, (2, 3, 4), initial="mode1")
    lin = prob.evaluate((4,))
    sat = prob.saturated((4,), t_max=60.0)
    assert set(sat) >= {"J", "J_P_net", "J_P_abs", "J_D", "J_R", "saturated_time"}
    assert sat["saturated_time"] > 0  # the study's 100 J start saturates the 100 V motors
    assert sat["J"] > lin["J"]  # the saturated loop cannot beat the LQR optimum


def test_a_row_on_the_shared_schur_form_equals_one_from_fresh_decompositions(setup):
    # evaluate reads the indices and the damping labels off the design's Schur form of the closed
    # loop; recomputed here with their own Schur form (indices) and NumPy's eig (labels)
    from flexdamp.control import design_fast
    from flexdamp.metrics import fast_indices, modal_damping

    sc, fac = setup
    prob = PlacementProblem(sc.beam(), fac, 2, (1, 2, 3, 4), initial="all")
    for nodes in ((1, 4), (2, 3)):
        row = prob.evaluate(nodes)
        plant = assemble(sc.beam(), [fac(k) for k in nodes])
        Q, R = plant.state_weight(1e4), np.eye(plant.n_motors)
        d = design_fast(plant.A, plant.B, Q, R)
        assert d.closed_loop_schur is not None
        vals = fast_indices(plant, d.K, modal_initial_state(plant, "all"), Q, R)
        assert (row["J"], row["J_P_net"], row["J_D"], row["J_R"]) == (vals["J"], vals["J_P"], vals["J_D"], vals["J_R"])
        zeta = modal_damping(plant, d.K, open_loop=False)["zeta_closed"]
        assert row["zeta_min"] == pytest.approx(zeta.min(), rel=1e-12)
        assert row["zeta_1"] == pytest.approx(zeta.iloc[0], rel=1e-12)


def test_a_placement_that_runs_out_of_memory_is_an_error_row_not_the_end_of_the_search(setup, monkeypatch):
    sc, fac = setup
    real = PlacementProblem._evaluate_into

    def starved(self, row, nodes):
        if tuple(nodes) == (1, 2):
            raise MemoryError("Unable to allocate 47.2 GiB")
        return real(self, row, nodes)

    monkeypatch.setattr(PlacementProblem, "_evaluate_into", starved)
    table, _ = place(PlacementProblem(sc.beam(), fac, 2, (1, 2, 3, 4)))
    bad = table[table["error"] != ""]
    assert list(bad["nodes"]) == [(1, 2)] and "MemoryError" in bad["error"].iloc[0]
    assert bad["rank"].iloc[0] == len(table) == 6  # ranked last, the other five ranked
