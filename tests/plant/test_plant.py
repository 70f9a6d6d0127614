"""Plant assembly against the hand-written matrices of Eqs. 4.6/4.11 and energy identities."""

import numpy as np
import pytest

from flexdamp.actuators import DCMotor, ProofMass, ReactionWheel
from flexdamp.metrics import quadratic_forms
from flexdamp.plant import assemble
from flexdamp.structure import Beam

K_T, K_B, R_A = 0.4237, 0.4237, 2.3
G = 8.0851e-4
MOTOR = DCMotor(K_T, K_B, R_A)
M1, I1, M2, I2 = 8.0, 8.0, 12.0, 12.0


def beam(n=4):
    return Beam(20.16, 1.339e7, 34.3, n)


def clamped_beam_matrices(b):
    M, K = b.free_free_matrices()
    return M[2:, 2:], K[2:, 2:]


def plants():
    b = beam()
    return {
        "bare": assemble(b, []),
        "proof_mass": assemble(b, [ProofMass(k, MOTOR) for k in (2, 3, 4)]),
        "reaction_wheel": assemble(b, [ReactionWheel(k, MOTOR) for k in (2, 3, 4)]),
        "mixed": assemble(b, [ProofMass(4, MOTOR), ReactionWheel(4, MOTOR), ReactionWheel(2, MOTOR)]),
    }


PLANTS = plants()


@pytest.mark.parametrize("name", list(PLANTS))
def test_matrices_symmetric_and_definite(name):
    p = PLANTS[name]
    for X in (p.M, p.K, p.C):
        np.testing.assert_allclose(X, X.T, rtol=0, atol=1e-12 * max(np.abs(X).max(), 1.0))
    assert np.linalg.eigvalsh(p.M).min() > 0
    lamK = np.linalg.eigvalsh(p.K)
    assert lamK.min() >= -1e-10 * lamK.max()
    if p.n_motors:
        lamC = np.linalg.eigvalsh(p.C)
        assert lamC.min() >= -1e-12 * lamC.max()


def _expected(b, kind, nodes, extra_block):
    """Hand-assembled M, C, K, F: clamped beam plus the actuator terms of Eq. 4.6 / 4.11 (ordering:
    beam.y1, beam.beta1, ..., beam.yn, beam.betan, then one coordinate per actuator)."""
    Mb, Kb = clamped_beam_matrices(b)
    nb = Mb.shape[0]
    n = nb + len(nodes)
    M = np.zeros((n, n))
    K = np.zeros((n, n))
    C = np.zeros((n, n))
    F = np.zeros((n, len(nodes)))
    M[:nb, :nb] = Mb
    K[:nb, :nb] = Kb
    for j, node in enumerate(nodes):
        y, beta, a = 2 * (node - 1), 2 * (node - 1) + 1, nb + j
        if kind == "proof_mass":  # Eq. 4.6
            M[y, y] += M1 + M2
            M[beta, beta] += I1 + I2
            M[y, a] += M2
            M[a, y] += M2
            M[a, a] += M2
        else:  # Eq. 4.11
            M[y, y] += M1 + M2
            M[beta, beta] += I1 + I2
            M[beta, a] += I2
            M[a, beta] += I2
            M[a, a] += I2
        C[a, a] = K_T * K_B / (G**2 * R_A)
        F[a, j] = K_T / (G * R_A)
    return M, C, K, F


@pytest.mark.parametrize("kind,cls", [("proof_mass", ProofMass), ("reaction_wheel", ReactionWheel)])
@pytest.mark.parametrize("nodes", [(4,), (2, 3, 4), (1, 3)])
def test_assembled_blocks_match_hand_written_equations(kind, cls, nodes):
    b = beam()
    p = assemble(b, [cls(k, MOTOR) for k in nodes])
    coord = "x" if kind == "proof_mass" else "theta"
    expected_names = tuple(f"beam.{s}{k}" for k in range(1, 5) for s in ("y", "beta")) + tuple(
        f"{kind}[{j + 1}].{coord}" for j in range(len(nodes))
    )
    assert p.coordinates == expected_names
    M, C, K, F = _expected(b, kind, nodes, None)
    np.testing.assert_allclose(p.M, M, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(p.K, K, rtol=1e-12, atol=1e-6)
    np.testing.assert_allclose(p.C, C, rtol=1e-12, atol=0)
    np.testing.assert_allclose(p.F, F, rtol=1e-12, atol=0)
    # motor shaft speed: xdot / G_p, thetadot / G_r
    S = np.zeros((len(nodes), p.n_q))
    for j in range(len(nodes)):
        S[j, 8 + j] = 1 / G
    np.testing.assert_allclose(p.shaft_speed, S, rtol=1e-12)
    assert p.n_q == 8 + len(nodes) and p.n_states == 2 * p.n_q and p.n_motors == len(nodes)
    np.testing.assert_allclose(p.K_B, K_B)
    np.testing.assert_allclose(p.R_a, R_A)


def test_state_space_from_second_order_form():
    p = PLANTS["mixed"]
    rng = np.random.default_rng(0)
    q, qd, V = rng.normal(size=p.n_q), rng.normal(size=p.n_q), rng.normal(size=p.n_motors)
    qdd = np.linalg.solve(p.M, p.F @ V - p.C @ qd - p.K @ q)
    xdot = p.A @ np.concatenate([q, qd]) + p.B @ V
    np.testing.assert_allclose(xdot[: p.n_q], qd, rtol=1e-14)
    np.testing.assert_allclose(xdot[p.n_q :], qdd, rtol=1e-9, atol=1e-9 * np.abs(qdd).max())


@pytest.mark.parametrize("name", list(PLANTS))
def test_energy_matrix_is_kinetic_plus_strain(name):
    p = PLANTS[name]
    rng = np.random.default_rng(1)
    for _ in range(3):
        q, qd = rng.normal(size=p.n_q), rng.normal(size=p.n_q)
        x = np.concatenate([q, qd])
        expected = 0.5 * qd @ p.M @ qd + 0.5 * q @ p.K @ q
        assert p.energy(x) == pytest.approx(expected, rel=1e-13)
        assert x @ p.energy_matrix @ x == pytest.approx(expected, rel=1e-13)
    X = rng.normal(size=(p.n_states, 5))
    np.testing.assert_allclose(p.energy(X), [p.energy(X[:, k]) for k in range(5)], rtol=1e-13)


def test_kinetic_energy_of_rigid_bodies_by_hand():
    """Proof mass at the tip: T = 1/2 (m1 + m2) y^2 + m2 y x + 1/2 m2 x^2 + 1/2 (I1 + I2) b^2 + beam part (Eq. 4.1)."""
    b = beam()
    p = assemble(b, [ProofMass(4, MOTOR)])
    Mb, _ = clamped_beam_matrices(b)
    rng = np.random.default_rng(2)
    qd = rng.normal(size=p.n_q)
    yd, bd, xd = qd[6], qd[7], qd[8]
    T = 0.5 * qd[:8] @ Mb @ qd[:8] + 0.5 * (M1 + M2) * yd**2 + M2 * yd * xd + 0.5 * M2 * xd**2 + 0.5 * (I1 + I2) * bd**2
    assert 0.5 * qd @ p.M @ qd == pytest.approx(T, rel=1e-13)


def test_dissipation_is_the_back_emf_power():
    """dE/dt = qdot' F V - qdot' C qdot: with V = 0 the power lost is sum K_B K_T omega^2 / R_a = sum R_a i^2."""
    p = PLANTS["mixed"]
    n = p.n_q
    W = p.energy_matrix
    D = np.zeros((2 * n, 2 * n))
    D[n:, n:] = p.C
    np.testing.assert_allclose(W @ p.A + p.A.T @ W, -D, atol=1e-9 * np.abs(p.A.T @ W).max())
    rng = np.random.default_rng(3)
    x = rng.normal(size=2 * n)
    i = p.currents(x, np.zeros(p.n_motors))
    omega = p.shaft_speed @ x[n:]
    np.testing.assert_allclose(i, -K_B * omega / R_A, rtol=1e-13)
    assert x[n:] @ p.C @ x[n:] == pytest.approx(np.sum(R_A * i**2), rel=1e-12)


def test_quadratic_forms_of_power_and_copper_loss():
    p = PLANTS["mixed"]
    n, m = p.n_states, p.n_motors
    Q, R = 1e4 * np.eye(n), np.eye(m)
    forms = quadratic_forms(p, Q, R)
    rng = np.random.default_rng(4)
    x, V = rng.normal(size=n), 50 * rng.normal(size=m)
    w = np.concatenate([x, V])
    omega = p.shaft_speed @ x[p.n_q :]
    i = (V - K_B * omega) / R_A  # Eq. 4.3 and i = (V - K_B omega) / R_a
    assert w @ forms["J"] @ w == pytest.approx(0.5 * (x @ Q @ x + V @ R @ V), rel=1e-13)
    assert w @ forms["J_P"] @ w == pytest.approx(np.sum(V * i), rel=1e-12)
    assert w @ forms["J_R"] @ w == pytest.approx(np.sum(R_A * i**2), rel=1e-12)
    assert w @ forms["J_D"] @ w == pytest.approx(p.energy(x), rel=1e-13)
    for k in range(m):
        assert w @ forms[f"P{k}"] @ w == pytest.approx(V[k] * i[k], rel=1e-12)


def test_locked_modes_hold_actuator_coordinates_fixed():
    b = beam()
    p = PLANTS["proof_mass"]
    locked = p.locked_modes()
    # the same as the beam with the actuators' total masses and inertias lumped at their nodes
    Mb, Kb = clamped_beam_matrices(b)
    Ml = Mb.copy()
    for node in (2, 3, 4):
        Ml[2 * node - 2, 2 * node - 2] += M1 + M2
        Ml[2 * node - 1, 2 * node - 1] += I1 + I2
    lam = np.sort(np.linalg.eigvals(np.linalg.solve(Ml, Kb)).real)
    np.testing.assert_allclose(locked.omega, np.sqrt(lam), rtol=1e-9)
    np.testing.assert_array_equal(locked.shapes[p.actuator_coordinates], 0.0)
    # free actuators: three rigid-body (zero-frequency) modes of the proof masses
    omega = p.modes().omega
    assert np.sum(omega < 1e-6 * omega.max()) == 3


def test_tip_row_and_deflection():
    p = PLANTS["reaction_wheel"]
    q = np.zeros(p.n_q)
    q[p.index("beam.y4")] = 0.3
    q[p.index("reaction_wheel[3].theta")] = 7.0  # actuator coordinate: no beam motion
    assert p.tip_row @ q == pytest.approx(0.3)
    assert p.deflection(q, np.array([20.16]))[0] == pytest.approx(0.3)
