"""A fast Riccati solver for many similar designs (placement searches, sweeps).

The classical Schur method on the balanced Hamiltonian matrix
``H = [[A, -B R^-1 B'], [-Q, -A']]``: the stable invariant subspace ``[U11; U21]``
gives ``S = U21 U11^-1``. It is several times faster than the QZ method on the
extended pencil that SciPy uses, at the price of needing ``R`` well conditioned
(always true here: ``R`` is a diagonal of motor weights). Every result is checked
by its residual; :func:`flexdamp.control.lqr` stays the reference.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from .lqr import LQRDesign, RiccatiAccuracyError, lqr, weight_matrix

__all__ = ["care_schur", "lqr_fast"]


def care_schur(A: NDArray, B: NDArray, Q: NDArray, R: NDArray) -> NDArray[np.float64]:
    """Stabilising solution of ``A'S + SA - S B R^-1 B' S + Q = 0`` (no cross term)."""
    n = A.shape[0]
    G = B @ np.linalg.solve(R, B.T)
    H = np.block([[A, -G], [-Q, -A.T]])
    Hb, (scale, _) = sla.matrix_balance(H, permute=False, separate=True)
    _, U, sdim = sla.schur(Hb, sort="lhp")
    if sdim != n:
        raise RiccatiAccuracyError(f"Hamiltonian has {sdim} stable eigenvalues, expected {n}")
    U = scale[:, None] * U[:, :n]  # eigenvectors of H from those of the balanced copy
    S = np.linalg.solve(U[:n].T, U[n:].T).T
    return 0.5 * (S + S.T)


def lqr_fast(A: NDArray, B: NDArray, Q=1e4, R=1.0, *, residual_tol: float = 1e-8) -> LQRDesign:
    """Like :func:`flexdamp.control.lqr` (same checks), via :func:`care_schur`; falls back to
    :func:`lqr` when the Schur solution fails its residual or stability check."""
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = B.shape
    Qm, Rm = weight_matrix(Q, n, "Q"), weight_matrix(R, m, "R")
    try:
        S = care_schur(A, B, Qm, Rm)
    except (RiccatiAccuracyError, np.linalg.LinAlgError, ValueError):
        return lqr(A, B, Qm, Rm, residual_tol=residual_tol)
    K = np.linalg.solve(Rm, B.T @ S)
    terms = [A.T @ S, S @ A, S @ B @ K, Qm]
    rel = float(np.linalg.norm(terms[0] + terms[1] - terms[2] + terms[3]) / max(np.linalg.norm(t) for t in terms))
    eig = np.linalg.eigvals(A - B @ K)
    if not (np.isfinite(rel) and rel <= residual_tol and np.max(eig.real) < -1e-12 * max(1.0, np.abs(eig).max())):
        return lqr(A, B, Qm, Rm, residual_tol=residual_tol)
    return LQRDesign(K=K, S=S, Q=Qm, R=Rm, N=np.zeros((n, m)), residual=rel, closed_loop_eigenvalues=eig)
