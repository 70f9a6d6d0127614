"""Why V_max = 50 V lowers the root truss's J_D (the README's paragraph, the sensitivity table): the clipped
LQR swings the beam less on the root plate, a motion its Q = 1e4 I charges little, so J_D falls while J, the
cost the LQR minimises, rises above its unsaturated optimum.

Truths used: the optimum ``x0' S x0 / 2`` (a clipped loop cannot beat it: J rises; the unsaturated run
equals it), J_D split exactly (M-orthogonal) into the rigid swing's kinetic energy and the bending's, each
integrated along the saturated run (Simpson on a 0.5 ms record, then the exact Lyapunov remainder of the
unsaturated loop), summing back to the engine's J_D (a second method), and Radau runs of the cells printed
(a second integrator, slow tests); the energy LQR, whose cost is
J_D-like, as the counterfactual: there the same clipping raises J_D."""

import numpy as np
import pytest
from scipy.integrate import simpson

from flexdamp.metrics.lyapunov import state_integral
from flexdamp.scenario import load_scenario
from flexdamp.study.cases import prepare, run_case

KIND = "planar_truss"


@pytest.fixture(scope="module")
def runs():
    sc = load_scenario()
    assert sc.motor_params.V_max.value == 100.0  # the default the sensitivity halves
    plant, design = prepare(sc, KIND)  # V_max does not enter the design: one K at every limit
    n = plant.n_q
    w, U = np.linalg.eigh(plant.K)
    F = U[:, np.abs(w) <= 1e-9 * np.abs(w).max()]
    P = F @ np.linalg.solve(F.T @ plant.M @ F, F.T @ plant.M)  # M-orthogonal projection on the free positions
    M_swing = P.T @ plant.M @ P
    M_rest = (np.eye(n) - P).T @ plant.M @ (np.eye(n) - P)
    Acl = plant.A - plant.B @ design.K
    out = {}
    for vmax in (100.0, 50.0):
        for ini in ("mode1", "all"):
            cr = run_case(sc, KIND, None, ini, prepared=(plant, design), V_max=vmax, out_dt=5e-4)
            t, X = cr.result.t, cr.result.x
            q, v = X[:, :n], X[:, n:]
            Y = state_integral(Acl, X[-1])  # the remainder after t_end: the loop can no longer saturate
            swing = simpson(0.5 * np.einsum("ki,ij,kj->k", v, M_swing, v), x=t) + 0.5 * np.sum(M_swing * Y[n:, n:])
            bending = (simpson(0.5 * np.einsum("ki,ij,kj->k", v, M_rest, v) + 0.5 * np.einsum("ki,ij,kj->k", q,
                                                                                             plant.K, q), x=t)
                       + 0.5 * np.sum(M_rest * Y[n:, n:]) + 0.5 * np.sum(plant.K * Y[:n, :n]))
            out[vmax, ini] = dict(cr.row, swing=swing, bending=bending, J_opt=0.5 * cr.x0 @ design.S @ cr.x0)
    return out


def test_a_halved_voltage_limit_lowers_jd_as_printed(runs):
    jd = {k: r["J_D"] for k, r in runs.items()}
    assert (round(jd[100.0, "mode1"], 1), round(jd[50.0, "mode1"], 1)) == (54.3, 47.6)
    assert (round(jd[100.0, "all"], 1), round(jd[50.0, "all"], 1)) == (19.0, 13.3)
    assert round(100 * (jd[50.0, "mode1"] / jd[100.0, "mode1"] - 1)) == -12
    assert round(100 * (jd[50.0, "all"] / jd[100.0, "all"] - 1)) == -30
    assert runs[100.0, "mode1"]["saturated_time"] == 0.0 and round(runs[50.0, "mode1"]["saturated_time"], 2) == 0.11


def test_the_clipped_loop_is_worse_at_what_the_lqr_minimises(runs):
    r100, r50 = runs[100.0, "mode1"], runs[50.0, "mode1"]
    assert r100["J"] == pytest.approx(r100["J_opt"], rel=1e-8)  # unsaturated: the optimum
    assert round(100 * (r50["J"] / r50["J_opt"] - 1), 1) == 2.3
    assert round(100 * (runs[50.0, "all"]["J"] / runs[100.0, "all"]["J"] - 1)) == 40


def test_most_of_the_drop_is_the_rigid_swing_and_the_bending_falls_too(runs):
    for r in runs.values():
        assert r["swing"] + r["bending"] == pytest.approx(r["J_D"], rel=1e-4)  # the split sums to the engine's J_D
    s100, s50 = runs[100.0, "mode1"], runs[50.0, "mode1"]
    assert round(100 * s100["swing"] / s100["J_D"]) == 83
    assert (round(s100["swing"], 1), round(s50["swing"], 1)) == (45.1, 39.1)
    assert round(100 * (s50["swing"] / s100["swing"] - 1)) == -13
    assert round(100 * (s50["bending"] / s100["bending"] - 1)) == -8
    drop = s100["J_D"] - s50["J_D"]
    assert round(100 * (s100["swing"] - s50["swing"]) / drop) == 89


def test_under_the_energy_lqr_the_same_clipping_raises_jd():
    sc = load_scenario()
    prep = prepare(sc, KIND, controller="energy_lqr")
    jd = {v: run_case(sc, KIND, None, "mode1", prepared=prep, controller="energy_lqr", V_max=v).row["J_D"]
          for v in (100.0, 50.0)}
    assert (round(jd[100.0], 1), round(jd[50.0], 1)) == (10.2, 12.9)


@pytest.mark.slow
def test_the_drop_is_resolved_radau_agrees(runs):
    from flexdamp.simulate import RadauOptions

    sc = load_scenario()
    r = run_case(sc, KIND, None, "mode1", V_max=50.0, method="radau", options=RadauOptions(rtol=1e-9)).row
    assert r["integrator"] == "radau" and r["J_D"] == pytest.approx(runs[50.0, "mode1"]["J_D"], rel=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("controller, initial, vmax", [
    ("energy_lqr", "mode1", 100.0), ("energy_lqr", "mode1", 50.0), ("lqr", "all", 100.0), ("lqr", "all", 50.0)])
def test_the_other_printed_cells_radau_agrees(controller, initial, vmax):
    """The cells the README prints beside mode 1 (the energy LQR's 10.2 and 12.9 J s, all modes' 19.0 and
    13.3 J s, J's +40 %) by a second method: Radau (rtol 1e-7: agreement 1e-9 to 6e-9 measured)
    against the exact engine, every cell saturating (0.05-0.32 s)."""
    from flexdamp.simulate import RadauOptions

    sc = load_scenario()
    prep = prepare(sc, KIND, controller=controller)
    kw = dict(prepared=prep, controller=controller, V_max=vmax)
    exact = run_case(sc, KIND, None, initial, **kw).row
    radau = run_case(sc, KIND, None, initial, method="radau", options=RadauOptions(rtol=1e-7), **kw).row
    assert exact["saturated_time"] > 0.01
    for name in ("J", "J_D"):
        assert radau[name] == pytest.approx(exact[name], rel=1e-7), name
