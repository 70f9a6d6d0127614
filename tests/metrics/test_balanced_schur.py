"""One Schur form of the closed loop for the design check, the indices and the damping labels
(metrics.BalancedSchur), against independent routes: NumPy's eig (LAPACK dgeev), SciPy's
solve_continuous_lyapunov (unbalanced Bartels-Stewart) and the equations' own residuals."""

import numpy as np
import pytest
import scipy.linalg as sla

from flexdamp.actuators import ProofMass
from flexdamp.control import design_fast
from flexdamp.metrics import BalancedSchur, closed_loop_zeta, fast_indices, lyapunov_many, modal_damping
from flexdamp.plant import assemble, modal_initial_state
from flexdamp.structure import Beam

from support import MOTOR


@pytest.fixture(scope="module")
def loop():
    # the README example's plant: 20 elements, proof masses at 10, 15, 20 (86 states, ||A|| ~ 4e8)
    p = assemble(Beam(20.16, 1.339e7, 34.3, 20), [ProofMass(k, MOTOR) for k in (10, 15, 20)])
    d = design_fast(p.A, p.B, p.state_weight(1e4), np.eye(3))
    return p, d, p.A - p.B @ d.K


def _matched(lam, ref):
    """``ref`` reordered to ``lam`` (nearest, one to one)."""
    idx = [int(np.argmin(np.abs(ref - v))) for v in lam]
    assert len(set(idx)) == len(idx)
    return ref[idx]


def test_eigenvalues_are_dgeevs(loop):
    _, d, Acl = loop
    s = d.closed_loop_schur
    assert isinstance(s, BalancedSchur) and np.array_equal(s.matrix, Acl)
    lam = s.eigenvalues
    ref = _matched(lam, np.linalg.eigvals(Acl))
    assert np.max(np.abs(lam - ref) / np.abs(ref)) < 1e-12
    np.testing.assert_array_equal(np.sort_complex(d.closed_loop_eigenvalues), np.sort_complex(lam))
    assert s.max_real == pytest.approx(np.max(ref.real), rel=1e-12)
    # conjugate pairs exactly conjugate, real eigenvalues exactly real (the damping labels rely on it)
    assert np.array_equal(np.sort_complex(lam), np.sort_complex(lam.conj()))


def test_eigenvectors_solve_the_eigenproblem(loop):
    _, d, Acl = loop
    s = d.closed_loop_schur
    lam, V = s.eigenvectors()
    # relative residual ||A v - lambda v|| / (||A|| ||v||), in the balanced coordinates the form is exact in
    Db = s.d
    Ab = Acl / Db[:, None] * Db[None, :]
    Vb = V / Db[:, None]
    res = np.linalg.norm(Ab @ Vb - Vb * lam, axis=0) / (np.linalg.norm(Ab, 2) * np.linalg.norm(Vb, axis=0))
    assert res.max() < 1e-13
    # the same directions as dgeev's eigenvectors
    lo, Vo = np.linalg.eig(Acl)
    for j in range(0, len(lam), 7):
        i = int(np.argmin(np.abs(lo - lam[j])))
        c = (Vo[:, i].conj() @ V[:, j]) / (Vo[:, i].conj() @ Vo[:, i])
        assert np.linalg.norm(V[:, j] - c * Vo[:, i]) < 1e-9


def test_lyapunov_against_scipy_and_its_residual(loop):
    p, d, Acl = loop
    x0 = modal_initial_state(p, "all")
    C = -np.outer(x0, x0)
    (Y,), max_real = lyapunov_many(Acl, [C], d.closed_loop_schur)
    (Y2,), _ = lyapunov_many(Acl, [C])
    np.testing.assert_array_equal(Y, Y2)  # the shared form is the one a fresh solve makes
    assert max_real < 0
    Db = d.closed_loop_schur.d
    Ab, Cb = Acl / Db[:, None] * Db[None, :], C / Db[:, None] / Db[None, :]

    def residual(X):  # relative, in the balanced coordinates (the unbalanced ||A|| is a few huge entries)
        Xb = X / Db[:, None] / Db[None, :]
        return np.linalg.norm(Ab @ Xb + Xb @ Ab.T - Cb) / (2 * np.linalg.norm(Ab) * np.linalg.norm(Xb))

    # SciPy's solver on the balanced equation (X = D X_b D exactly): the same algorithm, so this
    # guards the wiring (scalings, transposes); the residual is the independent check
    ref = Db[:, None] * sla.solve_continuous_lyapunov(Ab, Cb) * Db[None, :]
    assert np.abs(Y - ref).max() <= 1e-10 * np.abs(Y).max()
    assert residual(Y) < 1e-14
    # SciPy on the unbalanced matrix lands 5e-5 away, with a residual 1e3x larger: not the better answer
    raw = sla.solve_continuous_lyapunov(Acl, C)
    assert residual(raw) > 100 * residual(Y)


def test_a_schur_of_another_matrix_is_not_used(loop):
    p, d, Acl = loop
    x0 = modal_initial_state(p, "all")
    Q, R = p.state_weight(1e4), np.eye(3)
    other = BalancedSchur(Acl * 1.5)
    assert fast_indices(p, d.K, x0, Q, R, schur=other) == fast_indices(p, d.K, x0, Q, R)
    a = modal_damping(p, d.K, open_loop=False, schur=other)
    b = modal_damping(p, d.K, open_loop=False)
    np.testing.assert_array_equal(a["zeta_closed"], b["zeta_closed"])


def test_indices_and_labels_on_the_shared_form_equal_fresh_ones(loop):
    p, d, _ = loop
    x0 = modal_initial_state(p, "all")
    Q, R = p.state_weight(1e4), np.eye(3)
    assert fast_indices(p, d.K, x0, Q, R, schur=d.closed_loop_schur) == fast_indices(p, d.K, x0, Q, R)
    a = modal_damping(p, d.K, schur=d.closed_loop_schur)
    b = modal_damping(p, d.K)  # NumPy's eig
    for col in ("mode", "f_closed_hz", "zeta_closed", "f_open_hz", "zeta_open"):
        np.testing.assert_allclose(a[col], b[col], rtol=1e-12)
    np.testing.assert_allclose(a["participation"], b["participation"], rtol=1e-9)


def test_search_damping_ratios_are_the_tables_and_numpys(loop):
    # the search's zeta per beam mode (no table) is the table's zeta_closed, and each is the damping
    # ratio of an eigenvalue NumPy's dgeev finds for the closed loop (a second decomposition)
    p, d, Acl = loop
    zeta = closed_loop_zeta(p, d.K, schur=d.closed_loop_schur)
    table = modal_damping(p, d.K, open_loop=False)
    np.testing.assert_allclose(zeta, table["zeta_closed"], rtol=1e-12)
    lam = np.linalg.eigvals(Acl)
    ref = _matched(table["eigenvalue"].to_numpy(), lam)
    np.testing.assert_allclose(zeta, -ref.real / np.abs(ref), rtol=1e-9)
    assert zeta.shape == (p.locked_modes().frequencies_hz.size,)


def _refined_lyapunov(A, C, steps=4):
    # A X + X A' = C in longdouble (eps 1e-19): residuals in longdouble, corrections by the double
    # solver; the fixed point is the longdouble equation's solution, whatever the solver's own error
    X = lyapunov_many(A.astype(float), [C.astype(float)])[0][0].astype(np.longdouble)
    for _ in range(steps):
        X = X + lyapunov_many(A.astype(float), [(C - (A @ X + X @ A.T)).astype(float)])[0][0].astype(np.longdouble)
    return X


def test_indices_against_an_extended_precision_reference(loop):
    # the reference: the Riccati solution refined by Newton steps with longdouble residuals, its gain's
    # state integral refined likewise; two routes to its J (Y and 1/2 x0' S x0) agree to 1e-12
    p, d, _ = loop
    ld = np.longdouble
    A, B, Q = p.A.astype(ld), p.B.astype(ld), p.state_weight(1e4).astype(ld)
    S = d.S.astype(ld)
    for _ in range(3):
        K = B.T @ S
        res = A.T @ S + S @ A - S @ B @ K + Q
        dS = lyapunov_many((A - B @ K).astype(float).T, [-res.astype(float)])[0][0].astype(ld)
        S = S + 0.5 * (dS + dS.T)
    K = B.T @ S
    x0 = modal_initial_state(p, "all")
    Y = _refined_lyapunov(A - B @ K, -np.outer(x0, x0).astype(ld))
    J_ref = float(0.5 * (1e4 * np.trace(Y) + np.sum((K @ Y) * K)))
    x = x0.astype(ld)
    assert abs(J_ref - float(0.5 * x @ S @ x)) <= 1e-11 * J_ref
    J_D_ref = float(np.sum(p.energy_matrix.astype(ld) * Y))
    vals = fast_indices(p, d.K, x0, p.state_weight(1e4), np.eye(3), schur=d.closed_loop_schur)
    # measured 1.1e-8 and 1.5e-8 here (the Lyapunov solve's conditioning, not the gain: K is within
    # 1e-12 of the reference's); over the README's placements up to 2e-6 (benchmarks/place_accuracy.py)
    assert abs(vals["J"] - J_ref) <= 1e-6 * J_ref
    assert abs(vals["J_D"] - J_D_ref) <= 1e-6 * J_D_ref
    assert np.abs(d.K - K.astype(float)).max() <= 1e-9 * np.abs(d.K).max()
