"""The exact (Lyapunov) indices against a 25-digit eigen-solution of the same equations.

``x0' P x0 = tr(M Y)`` with ``Y = int x x' dt``; in 25 digits ``Y`` follows from the
eigenvalues and eigenvectors of the closed loop, ``Y = V [c_i c_j / -(l_i + l_j)] V'``
with ``c = V^-1 x0``, independent of any Schur-based solver."""

import mpmath as mp
import numpy as np
import pytest

from flexdamp.actuators import ProofMass
from flexdamp.control import lqr
from flexdamp.metrics import closed_loop_gramians
from flexdamp.metrics import solve_lyapunov
from flexdamp.metrics import quadratic_forms
from flexdamp.plant import assemble
from flexdamp.simulate import modal_initial_state
from flexdamp.structure import Beam

from support import MOTOR


def _state_integral_mp(Acl, x0):
    mp.mp.dps = 25
    lam, V = mp.eig(mp.matrix(Acl.tolist()))
    c = mp.inverse(V) * mp.matrix(x0.tolist())
    n = len(lam)
    Y = mp.matrix(n, n)
    for i in range(n):
        for j in range(n):
            Y[i, j] = -c[i] * c[j] / (lam[i] + lam[j])
    return V * Y * V.T


@pytest.mark.slow
def test_indices_of_a_46_state_beam_match_25_digits():
    p = assemble(Beam(20.16, 1.339e7, 34.3, 10), [ProofMass(k, MOTOR) for k in (5, 8, 10)])
    n = p.n_states
    d = lqr(p.A, p.B, 1e4, 1.0)
    x0 = modal_initial_state(p, "1,2,3,4,5,6,7,8")
    Acl = p.A - p.B @ d.K
    Y = _state_integral_mp(Acl, x0)
    L = np.vstack([np.eye(n), -d.K])
    forms = quadratic_forms(p, d.Q, d.R)
    X = closed_loop_gramians(p, d.K, d.Q, d.R)
    for name, tol in (("J", 1e-10), ("J_D", 1e-10), ("J_P", 1e-9), ("J_R", 1e-8)):
        M = L.T @ forms[name] @ L
        Mm = mp.matrix(M.tolist())
        truth = float(mp.re(sum(Mm[i, j] * Y[j, i] for i in range(n) for j in range(n))))
        assert abs(x0 @ X[name] @ x0 - truth) <= tol * abs(truth), name


def test_lyapunov_residual_of_a_stiff_206_state_loop():
    # ||Acl|| ~ 7e10 from a few entries, 4e5 once balanced: solved unbalanced (SciPy's
    # solve_continuous_lyapunov) the relative residual here is ~1e-7
    p = assemble(Beam(20.16, 1.339e7, 34.3, 50), [ProofMass(k, MOTOR) for k in (25, 38, 50)])
    d = lqr(p.A, p.B, 1e4, 1.0)
    n = p.n_states
    Acl = p.A - p.B @ d.K
    L = np.vstack([np.eye(n), -d.K])
    forms = quadratic_forms(p, d.Q, d.R)
    for name in ("J_D", "J_R"):
        M = L.T @ forms[name] @ L
        P = solve_lyapunov(Acl.T, -M)
        assert np.linalg.norm(Acl.T @ P + P @ Acl + M) <= 1e-9 * np.linalg.norm(M), name
