"""LQR against python-control, an ordered-Schur Hamiltonian solution and LQR theory."""

import control
import numpy as np
import pytest
import scipy.linalg as sla

from flexdamp.actuators import DCMotor, ProofMass, ReactionWheel
from flexdamp.control import NotStabilizableError, lqr, weight_matrix
from flexdamp.plant import assemble
from flexdamp.structure import Beam

MOTOR = DCMotor(0.4237, 0.4237, 2.3)


def plant(kind, n_el=4, nodes=(2, 3, 4)):
    cls = {"proof_mass": ProofMass, "reaction_wheel": ReactionWheel}[kind]
    return assemble(Beam(20.16, 1.339e7, 34.3, n_el), [cls(k, MOTOR) for k in nodes])


PLANTS = {k: plant(k) for k in ("proof_mass", "reaction_wheel")}


def hamiltonian_care(A, B, Q, R, newton_steps=4):
    """Stabilising CARE solution from the stable invariant subspace of the Hamiltonian (Laub's method),
    refined by Newton-Kleinman iterations (each a Lyapunov solve): unbalanced Laub alone is only good
    to ~1e-3 on these stiff, badly scaled plants."""
    n = A.shape[0]
    H = np.block([[A, -B @ np.linalg.solve(R, B.T)], [-Q, -A.T]])
    T, Z, sdim = sla.schur(H, output="real", sort="lhp")
    assert sdim == n
    U1, U2 = Z[:n, :n], Z[n:, :n]
    X = np.linalg.solve(U1.T, U2.T).T
    X = 0.5 * (X + X.T)
    for _ in range(newton_steps):
        K = np.linalg.solve(R, B.T @ X)
        Acl = A - B @ K
        assert np.linalg.eigvals(Acl).real.max() < 0
        X = sla.solve_continuous_lyapunov(Acl.T, -(Q + K.T @ R @ K))
        X = 0.5 * (X + X.T)
    return X


@pytest.mark.parametrize("kind", list(PLANTS))
def test_lqr_matches_python_control(kind):
    p = PLANTS[kind]
    d = lqr(p.A, p.B)
    Q, R = 1e4 * np.eye(p.n_states), np.eye(p.n_motors)
    K, S, E = control.lqr(p.A, p.B, Q, R)
    np.testing.assert_allclose(d.K, K, rtol=1e-6, atol=1e-6 * np.abs(K).max())
    np.testing.assert_allclose(d.S, S, rtol=1e-6, atol=1e-6 * np.abs(S).max())
    np.testing.assert_allclose(np.sort_complex(d.closed_loop_eigenvalues), np.sort_complex(E), rtol=1e-6)
    assert d.residual <= 1e-8


@pytest.mark.parametrize("kind", list(PLANTS))
def test_lqr_matches_hamiltonian_schur_solution(kind):
    p = plant(kind, n_el=2, nodes=(1, 2))
    Q, R = 1e4 * np.eye(p.n_states), np.eye(p.n_motors)
    d = lqr(p.A, p.B, Q, R)
    X = hamiltonian_care(p.A, p.B, Q, R)
    np.testing.assert_allclose(d.S, X, rtol=1e-6, atol=1e-7 * np.abs(X).max())
    np.testing.assert_allclose(d.K, np.linalg.solve(R, p.B.T @ X), rtol=1e-6, atol=1e-7 * np.abs(d.K).max())


@pytest.mark.parametrize("kind", list(PLANTS))
def test_lqr_theory_cost_and_stability(kind):
    p = PLANTS[kind]
    d = lqr(p.A, p.B)
    Acl = p.A - p.B @ d.K
    lam = np.linalg.eigvals(Acl)
    assert lam.real.max() < 0
    np.testing.assert_allclose(np.sort_complex(d.closed_loop_eigenvalues), np.sort_complex(lam), rtol=1e-9)
    # the cost of u = -Kx from x0 is x0' P x0 / 2 with the Lyapunov solution P; for the optimal K, P = S
    P = sla.solve_continuous_lyapunov(Acl.T, -(d.Q + d.K.T @ d.R @ d.K))
    np.testing.assert_allclose(d.S, P, rtol=1e-6, atol=1e-6 * np.abs(P).max())
    np.testing.assert_allclose(d.K, np.linalg.solve(d.R, p.B.T @ d.S), rtol=1e-10,
                               atol=1e-12 * np.abs(d.K).max())
    assert np.linalg.eigvalsh(d.S).min() > 0


def test_weights_scalar_diagonal_matrix_agree():
    p = plant("proof_mass", n_el=2, nodes=(1, 2))
    n, m = p.n_states, p.n_motors
    ref = lqr(p.A, p.B, 1e4 * np.eye(n), np.eye(m))
    for Q, R in ((1e4, 1.0), (np.full(n, 1e4), np.ones(m)), (1e4 * np.eye(n), 1.0), (1e4, np.eye(m))):
        d = lqr(p.A, p.B, Q, R)
        np.testing.assert_allclose(d.K, ref.K, rtol=1e-12)
        np.testing.assert_allclose(d.S, ref.S, rtol=1e-12)
    # a non-uniform diagonal is the same as the matrix with that diagonal, and matches python-control
    qd = np.linspace(1e3, 1e5, n)
    rd = np.array([0.5, 2.0])
    d1, d2 = lqr(p.A, p.B, qd, rd), lqr(p.A, p.B, np.diag(qd), np.diag(rd))
    np.testing.assert_allclose(d1.K, d2.K, rtol=1e-12)
    K, S, _ = control.lqr(p.A, p.B, np.diag(qd), np.diag(rd))
    np.testing.assert_allclose(d1.K, K, rtol=1e-6, atol=1e-6 * np.abs(K).max())
    np.testing.assert_allclose(weight_matrix(3.0, 4, "Q"), 3 * np.eye(4))
    np.testing.assert_allclose(weight_matrix([1, 2], 2, "Q"), np.diag([1.0, 2.0]))


def test_full_weight_matrix_matches_python_control():
    p = plant("reaction_wheel", n_el=2, nodes=(2,))
    rng = np.random.default_rng(5)
    L = rng.normal(size=(p.n_states, p.n_states))
    Q = 1e3 * (L @ L.T) + 1e2 * np.eye(p.n_states)
    d = lqr(p.A, p.B, Q, 2.0)
    K, S, _ = control.lqr(p.A, p.B, Q, 2.0 * np.eye(1))
    np.testing.assert_allclose(d.K, K, rtol=1e-6, atol=1e-6 * np.abs(K).max())
    np.testing.assert_allclose(d.S, S, rtol=1e-6, atol=1e-6 * np.abs(S).max())


def test_not_stabilizable_raises():
    # bare undamped beam: marginal modes and no input
    p = assemble(Beam(20.16, 1.339e7, 34.3, 2), [])
    with pytest.raises(NotStabilizableError):
        lqr(p.A, np.zeros((p.n_states, 1)))
    # an unstable mode the input cannot reach
    A = np.diag([1.0, -2.0])
    B = np.array([[0.0], [1.0]])
    with pytest.raises(NotStabilizableError):
        lqr(A, B)
    # ... while an uncontrollable *stable* mode is fine (stabilizable)
    d = lqr(np.diag([-1.0, 2.0]), np.array([[0.0], [1.0]]), Q=1.0, R=1.0)
    assert d.closed_loop_eigenvalues.real.max() < 0
    # scalar check against the closed form: a = 2, b = 1, q = r = 1 -> s = a + sqrt(a^2 + 1)
    assert d.S[1, 1] == pytest.approx(2 + np.sqrt(5), rel=1e-12)


def test_not_stabilizable_is_value_error_subclass():
    assert issubclass(NotStabilizableError, ValueError)


def test_bad_weights_raise():
    A, B = np.diag([-1.0, 2.0]), np.array([[0.0], [1.0]])
    with pytest.raises(ValueError, match="R"):
        lqr(A, B, R=-1.0)
    with pytest.raises(ValueError, match="Q"):
        lqr(A, B, Q=np.array([[1.0, 2.0], [0.0, 1.0]]))  # not symmetric


@pytest.mark.parametrize("change, match", [
    (dict(Q=-1.0), "Q: must be positive semidefinite (its smallest eigenvalue is -1)"),
    (dict(Q=np.diag([1.0, -1e-3, 1.0, 1.0])), "Q: must be positive semidefinite"),
    (dict(B=np.ones((3, 1))), "B: must have shape (n, m) with n = 4 rows"),
    (dict(A=np.ones((4, 3))), "A: must be a square (n, n) matrix"),
    (dict(N=np.zeros((3, 3))), "N: must have shape (n, m) = (4, 1)"),
    (dict(R="x"), "R: expected a number"),
])
def test_lqr_names_the_argument_that_is_wrong(change, match):
    # a two-mass oscillator: each error one line naming A, B, Q, R or N, never a numpy broadcast message
    A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [-2, 1, -0.01, 0], [1, -1, 0, -0.01]], float)
    args = dict(A=A, B=np.array([[0.0], [0.0], [1.0], [0.0]]), Q=1.0, R=1.0, N=None) | change
    with pytest.raises(ValueError) as info:
        lqr(args["A"], args["B"], args["Q"], args["R"], args["N"])
    assert str(info.value).startswith(match) and "\n" not in str(info.value), str(info.value)
