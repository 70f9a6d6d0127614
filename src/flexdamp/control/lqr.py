"""Infinite-horizon LQR with checked numerics."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

__all__ = ["care_hamiltonian", "LQRDesign", "lqr", "newton_refined", "weight_matrix", "NotStabilizableError", "RiccatiAccuracyError"]


class NotStabilizableError(ValueError):
    """The pair ``(A, B)`` has an uncontrollable mode with ``Re(lambda) >= 0``."""


#: The largest entry of A or B a design accepts (1/s^2 for a stiffness block: natural
#: frequencies to ~1e15 rad/s; a 400-element beam reaches ~1e15). Past it the
#: controllability and Riccati computations lose all accuracy against the O(1) entries
#: (modes reported "uncontrollable" at 1e49 rad/s) and then overflow.
MAX_ENTRY = 1e30


class PlantScaleError(ValueError):
    """Non-finite or overflowing matrices: an input out of range, not an unstabilizable plant."""


def check_scale(**matrices: NDArray) -> None:
    """``PlantScaleError`` naming the first matrix with a non-finite entry or one beyond :data:`MAX_ENTRY`.

    Overflowed plants used to surface as "not stabilizable" with modes at 1e88+1e153j.
    """
    for name, X in matrices.items():
        X = np.asarray(X, dtype=float)
        if not np.all(np.isfinite(X)):
            raise PlantScaleError(f"{name} has non-finite entries (an input overflowed)")
        big = float(np.abs(X).max()) if X.size else 0.0
        if big > MAX_ENTRY:
            raise PlantScaleError(f"{name} has entries up to {big:.3g}, beyond the {MAX_ENTRY:.0e} an LQR design "
                                  "resolves in double precision: the model's values span too many orders of magnitude")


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
    closed_loop_schur : BalancedSchur, optional
        The real Schur form of the balanced ``A - B K`` the eigenvalues were read from
        (:func:`flexdamp.control.design_fast`), for the indices and damping labels of a search
        to reuse; ``None`` from :func:`lqr`.
    """

    K: NDArray[np.float64]
    S: NDArray[np.float64]
    Q: NDArray[np.float64]
    R: NDArray[np.float64]
    N: NDArray[np.float64]
    residual: float
    closed_loop_eigenvalues: NDArray[np.complex128]
    closed_loop_schur: object = field(default=None, repr=False, compare=False)

    @property
    def stability_margin(self) -> float:
        """``-max Re(lambda)`` of the closed loop (1/s); > 0 when stable."""
        return float(-np.max(self.closed_loop_eigenvalues.real))

    def _summary(self) -> list[tuple[str, object]]:
        def weight(W: NDArray) -> str:
            d = np.diag(W)
            if np.allclose(W, np.diag(d)) and np.allclose(d, d[0]):
                return f"{d[0]:.4g} I"
            return f"matrix ({W.shape[0]}x{W.shape[1]})"

        lam = self.closed_loop_eigenvalues
        zeta = -lam.real / np.maximum(np.abs(lam), 1e-300)
        return [
            ("states", self.K.shape[1]), ("motors", self.K.shape[0]), ("Q", weight(self.Q)), ("R", weight(self.R)),
            ("Riccati residual", self.residual), ("stability margin (1/s)", self.stability_margin),
            ("least damping ratio", float(zeta.min()) if zeta.size else float("nan")),
        ]

    def __repr__(self) -> str:
        from .._repr import text_line

        s = dict(self._summary())
        return text_line("LQRDesign", [("states", s["states"]), ("motors", s["motors"]), ("Q", s["Q"]), ("R", s["R"]),
                                       ("residual", self.residual), ("margin", self.stability_margin)])

    def _repr_html_(self) -> str:
        from .._repr import html_table

        return html_table("LQRDesign", self._summary())


def weight_matrix(value: float | ArrayLike, n: int, name: str) -> NDArray[np.float64]:
    """Expand a scalar (times identity), a diagonal or a full matrix into an ``n x n`` weight: finite,
    symmetric and positive semidefinite (``ValueError`` naming ``name`` otherwise; a weight with a
    negative direction rewards the motion it should penalise)."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a number, {n} diagonal entries or a {n}x{n} matrix, "
                         f"got {type(value).__name__}") from None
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
    W = 0.5 * (W + W.T)
    low = float(np.linalg.eigvalsh(W).min()) if n else 0.0
    if low < -1e-10 * max(1.0, float(np.abs(W).max())):
        raise ValueError(f"{name}: must be positive semidefinite (its smallest eigenvalue is {low:.4g})")
    return W


def uncontrollable_modes(A: NDArray, B: NDArray, tol: float = 1e-9) -> list[complex]:
    """Eigenvalues with ``Re >= -tol |lambda|`` that fail the PBH test.

    For each such eigenvalue ``lambda`` (counted once) of algebraic multiplicity
    ``k``, ``W`` holds the left singular vectors of ``A - lambda I`` for those of
    its ``k`` smallest singular values below ``1e-8`` of the largest (the left
    eigenspace, of dimension ``g``). The mode is uncontrollable when
    ``sigma_min(W^H B) < 1e-8 ||B||`` (or ``g`` exceeds the number of inputs). Measuring ``B`` against ``||B||``, rather than
    ``[A - lambda I, B]`` against ``||A||``, keeps the test meaningful for fine
    beam meshes, whose ``||A||`` grows like the square of the highest frequency.
    """
    n, m = B.shape
    lam = np.linalg.eigvals(A)
    marginal = [v for v in lam if not v.real < -tol * max(1.0, abs(v))]
    scale_B = max(np.linalg.norm(B, 2), np.finfo(float).tiny)
    bad: list[complex] = []
    verdict: list[tuple[complex, bool]] = []
    for value in marginal:
        known = [b for c, b in verdict if abs(value - c) <= 1e-6 * max(1.0, abs(c))]
        if known:
            failed = known[0]
        else:
            k = int(np.sum(np.abs(lam - value) <= 1e-6 * max(1.0, abs(value))))
            U, s, _ = np.linalg.svd(A - value * np.eye(n))
            g = max(1, int(np.sum(s[n - max(k, 1) :] <= 1e-8 * s[0])))  # geometric multiplicity
            seen = np.linalg.svd(U[:, n - g :].conj().T @ B, compute_uv=False)
            failed = g > m or seen[-1] < 1e-8 * scale_B
            verdict.append((value, failed))
        if failed:
            bad.append(complex(value))
    return bad


def care_hamiltonian(A, B, Q, R, N) -> NDArray[np.float64]:
    """Stabilising CARE solution from the ordered real Schur form of the Hamiltonian.

    The cross term is removed first (``F = A - B R^-1 N'``, ``G = B R^-1 B'``,
    ``H = Q - N R^-1 N'``); the Hamiltonian ``[[F, -G], [-H, -F']]`` is balanced by a
    diagonal similarity ``D`` and reduced with its stable eigenvalues first; the stable
    subspace ``D U`` gives ``S = U21 U11^-1``. About ``25 (2n)^3`` flops, several times
    less than the QZ of SciPy's ``2n+m`` extended pencil. Balancing the whole
    Hamiltonian (not only ``A``) keeps the cost ``x0' S x0`` within ~1e-7 of SciPy's on
    the study's stiff plants (tested in ``tests/test_placement.py``).
    """
    n = A.shape[0]
    RinvB = np.linalg.solve(R, B.T)
    RinvN = np.linalg.solve(R, N.T)
    F = A - B @ RinvN
    G = B @ RinvB
    H = Q - N @ RinvN
    Ham = np.block([[F, -0.5 * (G + G.T)], [-0.5 * (H + H.T), -F.T]])
    Hb, (scale, _) = sla.matrix_balance(Ham, permute=False, separate=True)
    _, U, sdim = sla.schur(Hb, output="real", sort="lhp")
    if sdim != n:
        raise np.linalg.LinAlgError(f"the Hamiltonian has {sdim} stable eigenvalues, expected {n}")
    U = scale[:, None] * U[:, :n]
    S = np.linalg.solve(U[:n].T, U[n:].T).T
    return 0.5 * (S + S.T)


HAMILTONIAN_ABOVE = 100  # states; below, SciPy's solver costs milliseconds


def _checked(A, B, Q, R, N, S, eigenvalues: bool = True):
    """Symmetrised ``S``, gain, relative residual and closed-loop eigenvalues (``None`` unless ``eigenvalues``)."""
    S = 0.5 * (S + S.T)
    SBN = S @ B + N
    K = np.linalg.solve(R, SBN.T)
    terms = [A.T @ S, S @ A, SBN @ K, Q]
    res = terms[0] + terms[1] - terms[2] + terms[3]
    rel = float(np.linalg.norm(res) / max(max(np.linalg.norm(t) for t in terms), np.finfo(float).tiny))
    eig = np.linalg.eigvals(A - B @ K) if eigenvalues else None
    return S, K, rel, eig


def newton_refined(A, B, Q, R, N, S, K, rel, *, residual_tol: float, steps: int = 4):
    """``(S, K, rel)`` after Newton (Kleinman) steps from the stabilising gain ``K`` of ``S``, until the
    relative residual ``rel`` is at most ``residual_tol`` (at most ``steps``; none if it already is).

    Each step is the Lyapunov equation of the current gain's closed loop, in the cross-term-free form
    (``K0 = K - R^-1 N'``, ``A0 = A - B R^-1 N'``, ``Q0 = Q - N R^-1 N'``, so ``A0 - B K0 = A - B K``):
    ``(A0 - B K0)' S + S (A0 - B K0) + Q0 + K0' R K0 = 0``, the cost of ``u = -K x``. It converges
    quadratically, so where a Schur solver's residual lands just above the tolerance (stiff plants
    with many elements) one step is usually enough.
    """
    from ..metrics.gramians import solve_lyapunov

    if np.isfinite(rel) and rel <= residual_tol:
        return S, K, rel
    Rinv_Nt = np.linalg.solve(R, N.T)
    A0, Q0 = A - B @ Rinv_Nt, Q - N @ Rinv_Nt
    Q0 = 0.5 * (Q0 + Q0.T)
    for _ in range(steps):
        K0 = K - Rinv_Nt  # the shifted problem's gain
        S, K, rel, _ = _checked(A, B, Q, R, N, solve_lyapunov((A0 - B @ K0).T, -(Q0 + K0.T @ R @ K0)),
                                eigenvalues=False)
        if np.isfinite(rel) and rel <= residual_tol:
            break
    return S, K, rel


def lqr(
    A: ArrayLike,
    B: ArrayLike,
    Q: float | ArrayLike = 1e4,
    R: float | ArrayLike = 1.0,
    N: ArrayLike | None = None,
    *,
    residual_tol: float = 1e-8,
    method: str = "auto",
) -> LQRDesign:
    """Solve the continuous-time LQR problem with checked numerics.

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
    method : {"auto", "scipy", "hamiltonian"}
        ``"scipy"``: SciPy's balanced ``solve_continuous_are`` (QZ of the extended
        pencil), refined by up to four Newton steps (:func:`newton_refined`) where its
        residual misses ``residual_tol``. ``"hamiltonian"``: ordered real Schur form of the balanced
        Hamiltonian (several times faster for large ``n``), falling back to SciPy
        if it fails its checks. ``"auto"``: SciPy up to ``HAMILTONIAN_ABOVE``
        states, the Hamiltonian above.

    Raises
    ------
    NotStabilizableError
        If an unstable or marginal mode is uncontrollable.
    RiccatiAccuracyError
        If the residual exceeds ``residual_tol`` (after the Newton steps) or ``A - BK`` is not stable.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    if A.ndim != 2 or A.shape[0] != A.shape[1]:
        raise ValueError(f"A: must be a square (n, n) matrix, got shape {A.shape}")
    n = A.shape[0]
    if B.ndim != 2 or B.shape[0] != n:
        raise ValueError(f"B: must have shape (n, m) with n = {n} rows (A's), got shape {B.shape}")
    m = B.shape[1]
    Qm = weight_matrix(Q, n, "Q")
    Rm = weight_matrix(R, m, "R")
    if np.linalg.eigvalsh(Rm).min() <= 0:
        raise ValueError("R: must be positive definite")
    Nm = np.zeros((n, m)) if N is None else np.asarray(N, dtype=float)
    if Nm.shape != (n, m):
        raise ValueError(f"N: must have shape (n, m) = ({n}, {m}), got shape {Nm.shape}")
    check_scale(A=A, B=B, Q=Qm, R=Rm)

    def not_stabilizable() -> NotStabilizableError | None:
        # diagnosed only when the solve fails or leaves a marginal mode: no false alarms on good plants
        bad = uncontrollable_modes(A, B)
        if bad:
            return NotStabilizableError(
                f"(A, B) is not stabilizable: uncontrollable mode(s) at {', '.join(f'{v:.4g}' for v in bad[:4])}"
            )
        return None

    def stable(eig) -> bool:  # a marginal closed-loop mode (rigid-body drift) counts as unstable
        return bool(np.max(eig.real) < -1e-12 * max(1.0, np.abs(eig).max()))

    if method not in ("auto", "scipy", "hamiltonian"):
        raise ValueError(f"method: must be 'auto', 'scipy' or 'hamiltonian', got {method!r}")
    if method == "hamiltonian" or (method == "auto" and n > HAMILTONIAN_ABOVE):
        try:
            S, K, rel, eig = _checked(A, B, Qm, Rm, Nm, care_hamiltonian(A, B, Qm, Rm, Nm))
            if np.isfinite(rel) and rel <= residual_tol and stable(eig):
                return LQRDesign(K=K, S=S, Q=Qm, R=Rm, N=Nm, residual=rel, closed_loop_eigenvalues=eig)
        except (np.linalg.LinAlgError, ValueError):
            pass
    try:
        S = sla.solve_continuous_are(A, B, Qm, Rm, s=Nm, balanced=True)
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise not_stabilizable() or RiccatiAccuracyError(f"Riccati solve failed: {exc}") from None
    S, K, rel, eig = _checked(A, B, Qm, Rm, Nm, S)
    if not np.all(np.isfinite(K)) or not np.isfinite(rel):
        raise not_stabilizable() or RiccatiAccuracyError("Riccati solution is not finite")
    if not stable(eig):
        raise not_stabilizable() or RiccatiAccuracyError(
            f"closed loop is not asymptotically stable: max Re(lambda) = {np.max(eig.real):.3e}"
        )
    if rel > residual_tol:  # SciPy's solution is stabilising: Newton steps from it (1.8e-6 -> 1.4e-11, 86 states)
        try:
            S1, K1, rel1 = newton_refined(A, B, Qm, Rm, Nm, S, K, rel, residual_tol=residual_tol)
            eig1 = np.linalg.eigvals(A - B @ K1)
            if np.isfinite(rel1) and rel1 < rel and stable(eig1):
                S, K, rel, eig = S1, K1, rel1, eig1
        except (np.linalg.LinAlgError, ValueError):
            pass  # the residual check below says so
    if rel > residual_tol:
        raise RiccatiAccuracyError(f"Riccati residual {rel:.2e} exceeds tolerance {residual_tol:.1e}")
    return LQRDesign(K=K, S=S, Q=Qm, R=Rm, N=Nm, residual=rel, closed_loop_eigenvalues=eig)
