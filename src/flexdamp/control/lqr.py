"""Infinite-horizon LQR with checked numerics."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

__all__ = ["LQRDesign", "lqr", "weight_matrix", "NotStabilizableError", "RiccatiAccuracyError"]


class NotStabilizableError(ValueError):
    """The pair ``(A, B)`` has an uncontrollable mode with ``Re(lambda) >= 0``."""


class RiccatiAccuracyError(ArithmeticError):
    """The Riccati solution fails its residual check or does not stabilize."""


@dataclass(frozen=True)
class LQRDesign:
    """Full-state feedback ``u = -K x`` minimising ``1/2 int (x'Qx + u'Ru + 2x'Nu) dt``.

    Attributes
    ----------
    K : ndarray ``(m, n)``
        Gain (V per state unit).
    S : ndarray ``(n, n)``
        Stabilising Riccati solution; the optimal cost from ``x0`` is ``1/2 x0' S x0``.
    Q, R, N : ndarray
        Weights used.
    residual : float
        ``||A'S + SA - (SB+N) R^-1 (B'S+N') + Q||_F`` relative to the largest term.
    closed_loop_eigenvalues : ndarray
        Eigenvalues of ``A - B K``.
    """

    K: NDArray[np.float64]
    S: NDArray[np.float64]
    Q: NDArray[np.float64]
    R: NDArray[np.float64]
    N: NDArray[np.float64]
    residual: float
    closed_loop_eigenvalues: NDArray[np.complex128]

    @property
    def stability_margin(self) -> float:
        """``-max Re(lambda)`` of the closed loop (1/s); > 0 when stable."""
        return float(-np.max(self.closed_loop_eigenvalues.real))


def weight_matrix(value: float | ArrayLike, n: int, name: str) -> NDArray[np.float64]:
    """Expand a scalar, a diagonal or a full matrix into an ``n x n`` weight."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        W = float(arr) * np.eye(n)
    elif arr.ndim == 1:
        if arr.shape != (n,):
            raise ValueError(f"{name}: diagonal must have {n} entries, got {arr.shape[0]}")
        W = np.diag(arr)
    elif arr.shape == (n, n):
        W = arr.copy()
    else:
        raise ValueError(f"{name}: expected a scalar, {n} diagonal entries or a {n}x{n} matrix, got shape {arr.shape}")
    if not np.all(np.isfinite(W)):
        raise ValueError(f"{name}: entries must be finite")
    if not np.allclose(W, W.T, rtol=1e-10, atol=1e-12 * max(1.0, np.abs(W).max())):
        raise ValueError(f"{name}: must be symmetric")
    return 0.5 * (W + W.T)


def uncontrollable_modes(A: NDArray, B: NDArray, tol: float = 1e-9) -> list[complex]:
    """Eigenvalues with ``Re >= -tol |lambda|`` that fail the PBH rank test.

    The test runs on a balanced copy (a similarity, so controllability is
    unchanged) with ``B`` scaled to ``A``'s norm: the study's plants mix
    stiffness-over-mass entries near 1e7 with inputs near 10.
    """
    n = A.shape[0]
    Ab, (scale_vec, _) = sla.matrix_balance(A, permute=False, separate=True)
    Bb = B / scale_vec[:, None]
    norm_a = max(1.0, np.linalg.norm(Ab, 2))
    norm_b = np.linalg.norm(Bb, 2)
    if norm_b > 0:
        Bb = Bb * (norm_a / norm_b)
    lam = np.linalg.eigvals(Ab)
    bad = []
    for value in lam:
        if value.real < -tol * max(1.0, abs(value)):
            continue
        s = np.linalg.svd(np.hstack([Ab - value * np.eye(n), Bb]), compute_uv=False)
        if s[-1] < 1e-10 * norm_a:
            bad.append(complex(value))
    return bad


def lqr(
    A: ArrayLike,
    B: ArrayLike,
    Q: float | ArrayLike = 1e4,
    R: float | ArrayLike = 1.0,
    N: ArrayLike | None = None,
    *,
    residual_tol: float = 1e-8,
) -> LQRDesign:
    """Solve the continuous-time LQR problem with SciPy's balanced CARE solver.

    Parameters
    ----------
    A, B : array_like
        State-space matrices, ``(n, n)`` and ``(n, m)``.
    Q, R : float or array_like
        State and input weights: a scalar (times identity), a diagonal, or a matrix.
    N : array_like, optional
        State-input cross weight ``(n, m)``.
    residual_tol : float
        Largest accepted relative Riccati residual.

    Raises
    ------
    NotStabilizableError
        If an unstable or marginal mode is uncontrollable.
    RiccatiAccuracyError
        If the residual exceeds ``residual_tol`` or ``A - BK`` is not stable.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = B.shape
    Qm = weight_matrix(Q, n, "Q")
    Rm = weight_matrix(R, m, "R")
    if np.linalg.eigvalsh(Rm).min() <= 0:
        raise ValueError("R: must be positive definite")
    Nm = np.zeros((n, m)) if N is None else np.asarray(N, dtype=float).reshape(n, m)

    def not_stabilizable() -> NotStabilizableError | None:
        bad = uncontrollable_modes(A, B)
        if bad:
            return NotStabilizableError(
                f"(A, B) is not stabilizable: uncontrollable mode(s) at {', '.join(f'{v:.4g}' for v in bad[:4])}"
            )
        return None

    try:
        S = sla.solve_continuous_are(A, B, Qm, Rm, s=Nm, balanced=True)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise not_stabilizable() or RiccatiAccuracyError(f"Riccati solve failed: {exc}") from None
    S = 0.5 * (S + S.T)
    SBN = S @ B + Nm
    K = np.linalg.solve(Rm, SBN.T)
    terms = [A.T @ S, S @ A, SBN @ K, Qm]
    res = terms[0] + terms[1] - terms[2] + terms[3]
    rel = float(np.linalg.norm(res) / max(max(np.linalg.norm(t) for t in terms), np.finfo(float).tiny))
    eig = np.linalg.eigvals(A - B @ K)
    if not np.all(np.isfinite(K)) or not np.isfinite(rel):
        raise not_stabilizable() or RiccatiAccuracyError("Riccati solution is not finite")
    # a marginal closed-loop mode (rigid-body drift) counts as unstable
    if np.max(eig.real) >= -1e-12 * max(1.0, np.abs(eig).max()):
        raise not_stabilizable() or RiccatiAccuracyError(
            f"closed loop is not asymptotically stable: max Re(lambda) = {np.max(eig.real):.3e}"
        )
    if rel > residual_tol:
        raise RiccatiAccuracyError(f"Riccati residual {rel:.2e} exceeds tolerance {residual_tol:.1e}")
    return LQRDesign(K=K, S=S, Q=Qm, R=Rm, N=Nm, residual=rel, closed_loop_eigenvalues=eig)
