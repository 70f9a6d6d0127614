"""LQR for searches: the Hamiltonian-Schur Riccati solution, refined by Newton steps when needed.

A placement search designs hundreds of controllers for plants of the same family; SciPy's
balanced solver (:func:`flexdamp.control.lqr`) is the reference, and stays the fallback.
"""

from __future__ import annotations

import numpy as np

from ..metrics.gramians import BalancedSchur
from .lqr import LQRDesign, RiccatiAccuracyError, _checked, care_hamiltonian, lqr, newton_refined

__all__ = ["design_fast"]


def design_fast(A, B, Q, R, N=None, *, residual_tol: float = 1e-8, newton_steps: int = 4) -> LQRDesign:
    """LQR design for searches: Schur CARE, refined by Newton (Kleinman) steps when needed.

    :func:`flexdamp.control.lqr.care_hamiltonian` solves the Riccati equation (the
    Newton steps work on the cross-term-free form ``A - B R^-1 N'``, ``Q - N R^-1 N'``).
    On the study's stiff plants with many elements its relative residual sometimes lands
    just above ``residual_tol``; one Newton step (the Lyapunov equation of the current
    gain's closed loop, ``Acl' S + S Acl + Q + K'RK - ... = 0``) converges quadratically
    and fixes it for the cost of one Lyapunov solve. The same checks as
    :func:`flexdamp.control.lqr` apply (residual, asymptotic stability); if they still
    fail, the reference :func:`flexdamp.control.lqr` decides (and raises).

    The closed-loop eigenvalues come from one real Schur form of the balanced ``A - B K``
    (:class:`flexdamp.metrics.BalancedSchur`, kept as ``closed_loop_schur``), which a search
    reuses for the indices (:func:`flexdamp.metrics.fast_indices`) and the damping labels
    (:func:`flexdamp.metrics.modal_damping`) instead of decomposing the same matrix twice more.

    Parameters
    ----------
    A, B : array_like
        State-space matrices, ``(n, n)`` and ``(n, m)``.
    Q, R : ndarray
        Weight matrices, ``(n, n)`` and ``(m, m)`` (no scalars: a search builds them once).
    N : ndarray, optional
        State-input cross weight ``(n, m)``.
    residual_tol : float
        Largest accepted relative Riccati residual.
    newton_steps : int
        Most Newton steps before handing over to :func:`flexdamp.control.lqr`.

    Returns
    -------
    LQRDesign
    """
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    n, m = B.shape
    N = np.zeros((n, m)) if N is None else np.asarray(N, float)
    try:
        S, K, rel, _ = _checked(A, B, Q, R, N, care_hamiltonian(A, B, Q, R, N), eigenvalues=False)
        S, K, rel = newton_refined(A, B, Q, R, N, S, K, rel, residual_tol=residual_tol, steps=newton_steps)
        ok = bool(np.isfinite(rel) and rel <= residual_tol)
        if ok:
            schur = BalancedSchur(A - B @ K)
            eig = schur.eigenvalues
            ok = bool(np.max(eig.real) < -1e-12 * max(1.0, np.abs(eig).max()))
    except (RiccatiAccuracyError, np.linalg.LinAlgError, ValueError):
        ok = False
    if not ok:
        return lqr(A, B, Q, R, N, residual_tol=residual_tol)
    return LQRDesign(K=K, S=S, Q=Q, R=R, N=N, residual=rel, closed_loop_eigenvalues=eig, closed_loop_schur=schur)
