"""Why R_a = 1 Ohm flips 'planar truss mode1' (the report's sensitivity section, the README's paragraph): the
root truss's mode-1 J_D rises by 70 % (54.3 to 92.4 J s) although no run reaches the voltage limit, and the rise is the LQR design's answer to the
cheaper torque (K_T/R_a per volt), not the motors' stronger back-EMF damping (K_T K_B/R_a).

Truths used: the exact Lyapunov J_D (int E dt of the unsaturated loop) against the saturated engine's run (the
same number when the run never saturates: a second method); the two roles of R_a separated by re-weighting
the LQR's volts so that a newton-metre costs what it did."""

import numpy as np
import pytest

from flexdamp.control import lqr
from flexdamp.metrics.lyapunov import state_integral
from flexdamp.plant import modal_initial_state
from flexdamp.scenario import load_scenario
from flexdamp.study.cases import prepare, run_case

KIND = "planar_truss"


def _jd(plant, K, x0):
    return float(np.sum(plant.energy_matrix * state_integral(plant.A - plant.B @ K, x0)))


@pytest.fixture(scope="module")
def root_truss():
    out = {}
    for R_a in (2.3, 1.0):
        sc = load_scenario(None, {"motor": {"R_a": R_a}})
        plant, design = prepare(sc, KIND)
        x0 = modal_initial_state(plant, sc.initial_spec("mode1"), energy=sc.initial_energy("mode1"))
        out[R_a] = (sc, plant, design, x0)
    assert load_scenario().motor_params.R_a.value == 2.3  # the default the sensitivity moves from
    return out


def test_the_flip_is_unsaturated_so_the_saturated_run_is_the_lyapunov_value(root_truss):
    for R_a, (sc, plant, design, x0) in root_truss.items():
        run = run_case(sc, KIND, None, "mode1", prepared=(plant, design))
        assert run.row["saturated_time"] == 0.0, R_a
        assert run.row["J_D"] == pytest.approx(_jd(plant, design.K, x0), rel=1e-8)
    jd = {R_a: _jd(plant, design.K, x0) for R_a, (_, plant, design, x0) in root_truss.items()}
    assert round(jd[2.3], 1) == 54.3 and round(jd[1.0], 1) == 92.4  # as the README prints them
    assert round(100 * (jd[1.0] / jd[2.3] - 1)) == 70
    J = {R_a: run_case(sc, KIND, None, "mode1", prepared=(plant, design)).row["J"]
         for R_a, (sc, plant, design, _) in root_truss.items()}
    for R_a, (_, _, design, x0) in root_truss.items():  # unsaturated: the run's J is the optimum x0' S x0 / 2
        assert J[R_a] == pytest.approx(0.5 * x0 @ design.S @ x0, rel=1e-8)
    assert round(100 * (1 - J[1.0] / J[2.3])) == 33  # the design's own cost falls


def test_cheaper_torque_raises_jd_and_stronger_back_emf_alone_lowers_it(root_truss):
    _, p23, d23, x0 = root_truss[2.3]
    _, p1, _, _ = root_truss[1.0]
    default = _jd(p23, d23.K, x0)
    r = (2.3 / 1.0) ** 2  # volts cost (R_a ratio)^2 more: a newton-metre costs what it did at 2.3 Ohm
    same_torque_cost = lqr(p1.A, p1.B, p1.state_weight(1e4), r * np.eye(p1.n_motors))
    cheap_torque = lqr(p23.A, p23.B, p23.state_weight(1e4), np.eye(p23.n_motors) / r)
    # only the back-EMF stronger: J_D falls; only the torque cheaper (back-EMF as at 2.3 Ohm): J_D rises
    assert _jd(p1, same_torque_cost.K, x0) < default < _jd(p23, cheap_torque.K, x0)


def test_the_lqr_weight_charges_a_rigid_root_swing_far_less_per_joule_than_bending(root_truss):
    # x'Qx / E with the study's Q = 1e4 I: a velocity of the root plate's rotation (the beam carried rigidly)
    # against a velocity in the locked mode-1 shape (the shape of the start)
    sc, plant, _, x0 = root_truss[2.3]
    assert np.allclose(plant.state_weight(1e4), 1e4 * np.eye(plant.n_states))
    n = plant.n_states // 2
    swing = np.zeros(2 * n)
    swing[n + plant.index("planar_truss[1].theta")] = 1.0
    bend = np.zeros(2 * n)
    bend[n:] = x0[:n]

    def per_joule(x):
        return 1e4 * (x @ x) / plant.energy(x)

    assert per_joule(swing) * 100 < per_joule(bend)


def test_most_of_jd_is_the_rigid_swing_and_both_it_and_the_bending_rise(root_truss):
    """J_D split exactly (M-orthogonal): the kinetic energy of the velocity's part in the positions the
    stiffness does not hold (the swing of the beam on the root plate), the rest of the kinetic energy, and the
    strain energy; each a Lyapunov integral of the same unsaturated loop."""
    parts = {}
    for R_a, (_, plant, design, x0) in root_truss.items():
        n = plant.n_q
        M, K = plant.M, plant.K
        w, U = np.linalg.eigh(K)
        F = U[:, np.abs(w) <= 1e-9 * np.abs(w).max()]
        P = F @ np.linalg.solve(F.T @ M @ F, F.T @ M)  # M-orthogonal projection on the free positions
        Y = state_integral(plant.A - plant.B @ design.K, x0)
        Yv, Yq = Y[n:, n:], Y[:n, :n]
        swing = 0.5 * np.sum((P.T @ M @ P) * Yv)
        rest = 0.5 * np.sum(((np.eye(n) - P).T @ M @ (np.eye(n) - P)) * Yv)
        strain = 0.5 * np.sum(K * Yq)
        assert swing + rest + strain == pytest.approx(_jd(plant, design.K, x0), rel=1e-9)  # the split is exact
        parts[R_a] = (swing, rest + strain)
    assert round(100 * parts[2.3][0] / sum(parts[2.3])) == 83  # the swing: most of J_D
    assert round(100 * (parts[1.0][0] / parts[2.3][0] - 1)) == 74
    assert round(100 * (parts[1.0][1] / parts[2.3][1] - 1)) == 54  # the bending rises too: nothing traded
