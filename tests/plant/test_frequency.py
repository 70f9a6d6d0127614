"""Disturbance inputs, frequency response (against python-control) and white-noise RMS
(against an analytic single-mode case, the sampled process's discrete Lyapunov equation and Parseval)."""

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


def test_rms_against_the_sampled_process_and_the_spectrum():
    """Two methods independent of the continuous Lyapunov solve: (1) the exactly discretised
    white-noise system (Van Loan) sampled at h has the continuous process's stationary covariance, the
    discrete Lyapunov solution of ``X = Ad X Ad' + Qd``, for any h; (2) Parseval: the variance is
    ``W / pi int_0^inf |G(i w)|^2 dw`` over the tip's frequency response (the resolvent, computed here)."""
    from scipy.integrate import quad

    p = assemble(Beam(20.16, 1.339e7, 34.3, 1), structural_damping=0.05)
    d = p.disturbance_input()
    W = 1.0e4
    rms = white_noise_rms(p, d, W)
    E = disturbance_matrix(p, d)
    n = p.n_states
    c = np.concatenate([p.tip_row, np.zeros(p.n_q)])
    for h in (2e-3, 0.05):
        V = sla.expm(np.block([[-p.A, W * E @ E.T], [np.zeros((n, n)), p.A.T]]) * h)
        Ad = V[n:, n:].T
        Qd = Ad @ V[:n, n:]
        Xd = sla.solve_discrete_lyapunov(Ad, 0.5 * (Qd + Qd.T))
        assert np.sqrt(c @ Xd @ c) == pytest.approx(rms, rel=1e-9)
    peaks = sorted(set(np.round(np.abs(np.linalg.eigvals(p.A).imag), 6)) - {0.0})
    G2 = lambda w: abs(c @ np.linalg.solve(1j * w * np.eye(n) - p.A, E[:, 0])) ** 2  # noqa: E731
    # break points around each damped natural frequency, where |G|^2 peaks
    edges = [0.0] + [f * w for w in peaks for f in (0.5, 0.9, 1.0, 1.1, 2.0)] + [50 * max(peaks)]
    edges = sorted(set(edges))
    var = sum(quad(G2, a, b, limit=200, epsrel=1e-11)[0] for a, b in zip(edges[:-1], edges[1:]))
    var += quad(G2, edges[-1], np.inf, limit=200, epsrel=1e-11)[0]
    assert np.sqrt(W / np.pi * var) == pytest.approx(rms, rel=1e-7)
