"""Disturbance inputs, frequency response (against python-control) and white-noise RMS
(against an analytic single-mode case and a Monte Carlo run)."""

import control
import numpy as np
import pytest
import scipy.linalg as sla
from flexdamp.actuators import DCMotor, ProofMass
from flexdamp.control import lqr
from flexdamp.plant import assemble, disturbance_matrix, frequency_response, white_noise_rms
from flexdamp.structure import Beam

MOTOR = DCMotor(0.4237, 0.4237, 2.3)
BEAM = Beam(20.16, 1.339e7, 34.3, 4)


def test_tip_force_load_vector_is_the_tip_row():
    p = assemble(BEAM, [ProofMass(k, MOTOR) for k in (2, 3, 4)])
    np.testing.assert_array_equal(p.disturbance_input("tip"), p.tip_row)
    assert p.disturbance_input(2, "moment") @ p.nodal_map[5] == 1.0
    with pytest.raises(ValueError, match="node"):
        p.disturbance_input(9)
    with pytest.raises(ValueError, match="kind"):
        p.disturbance_input(1, "torque")


def test_static_tip_compliance_of_the_bare_beam():
    p = assemble(BEAM)
    G0 = frequency_response(p, [0.0], p.disturbance_input())[0]
    assert G0.real == pytest.approx(20.16**3 / (3 * 1.339e7), rel=1e-12)  # P L^3 / 3 EI, cubic elements exact


@pytest.mark.parametrize("closed", [False, True])
def test_frequency_response_matches_python_control(closed):
    p = assemble(BEAM, [ProofMass(k, MOTOR) for k in (2, 3, 4)], structural_damping=0.01)
    K = lqr(p.A, p.B, 1e4, 1.0).K if closed else None
    w = np.logspace(-1, 3, 200)
    G = frequency_response(p, w, p.disturbance_input(), K=K)
    A = p.A if K is None else p.A - p.B @ K
    sys = control.ss(A, disturbance_matrix(p, p.disturbance_input()), np.concatenate([p.tip_row, np.zeros(p.n_q)])[None], 0)
    fr = control.frequency_response(sys, w)
    np.testing.assert_allclose(np.abs(G), np.squeeze(fr.magnitude), rtol=1e-8)
    np.testing.assert_allclose(np.unwrap(np.angle(G)), np.unwrap(np.squeeze(fr.phase)), atol=1e-8)


def test_rms_single_mode_analytic():
    # one element, damped: the RMS from the Lyapunov equation equals the modal sum when only
    # one mode responds; check the general formula on a single-DOF system m x'' + c x' + k x = w
    m, c, k, W = 2.0, 0.3, 50.0, 0.7
    A = np.array([[0, 1], [-k / m, -c / m]])
    E = np.array([[0], [1 / m]])
    X = sla.solve_continuous_lyapunov(A, -W * E @ E.T)
    assert X[0, 0] == pytest.approx(W / (2 * c * k), rel=1e-12)


@pytest.mark.slow
def test_rms_against_monte_carlo():
    p = assemble(Beam(20.16, 1.339e7, 34.3, 1), structural_damping=0.05)
    d = p.disturbance_input()
    W = 1.0e4
    rms = white_noise_rms(p, d, W)
    # exact discretisation (Van Loan) of the white-noise-driven system, sampled
    E = disturbance_matrix(p, d)
    n, h = p.n_states, 2e-3
    Z = np.block([[-p.A, W * E @ E.T], [np.zeros((n, n)), p.A.T]]) * h
    V = sla.expm(Z)
    Ad = V[n:, n:].T
    Qd = Ad @ V[:n, n:]
    L = np.linalg.cholesky(0.5 * (Qd + Qd.T) + 1e-30 * np.eye(n))
    rng = np.random.default_rng(1)
    c = np.concatenate([p.tip_row, np.zeros(p.n_q)])
    N, burn = 400_000, 5_000
    x = np.zeros(n)
    ys = np.empty(N)
    noise = rng.standard_normal((N + burn, n)) @ L.T
    for i in range(N + burn):
        x = Ad @ x + noise[i]
        if i >= burn:
            ys[i - burn] = c @ x
    assert np.sqrt(np.mean(ys**2)) == pytest.approx(rms, rel=0.03)
