"""Integrals of quadratic forms along the unsaturated closed loop (Lyapunov equations)."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from ..plant import Plant
from .forms import quadratic_forms

__all__ = ["closed_loop_gramians", "loop_gramians", "lyapunov_many", "solve_lyapunov"]


def lyapunov_many(A: NDArray, Cs: list[NDArray]) -> tuple[list[NDArray], float]:
    """Solve ``A X + X A' = C`` for every ``C`` in ``Cs`` with one Schur form of ``A``.

    ``A`` is first balanced, ``A_b = D^-1 A D`` with ``D`` a diagonal of powers of two
    (:func:`scipy.linalg.matrix_balance`, no permutation), and ``A_b X_b + X_b A_b' =
    D^-1 C D^-1`` is solved by SciPy's steps (real Schur form, ``trsyl``), ``X = D X_b D``.
    The scaling is exact, but the Schur form's backward error is ``eps ||A_b||`` instead
    of ``eps ||A||``: on the stiff motor plants, whose ``||A||`` is dominated by a few
    large entries, that is 1e5x less. On a 206-state closed loop the relative residual
    falls from 1e-8 to 1e-13 and ``J``, ``J_D`` come 100x closer to a 25-digit solution
    (4e-9); ``J_P``, ``J_R`` stay about 1e-5 of the initial energy off either way (the
    current is a small difference of large terms). The ``O(n^3)`` Schur decomposition is
    done once for all forms.

    Returns
    -------
    solutions : list of ndarray
    max_real : float
        Largest real part of the eigenvalues of ``A`` (the diagonal of LAPACK's
        standardised real Schur form).
    """
    A = np.asarray(A, dtype=float)
    if A.size:
        _, (d, _) = sla.matrix_balance(A, permute=False, separate=True)
    else:
        d = np.ones(0)
    r, u = sla.schur(A / d[:, None] * d[None, :], output="real")
    trsyl = sla.get_lapack_funcs("trsyl", (r,))
    out = []
    for C in Cs:
        Cb = np.asarray(C, dtype=float) / d[:, None] / d[None, :]
        f = u.T.dot(Cb.dot(u))
        y, scale, info = trsyl(r, r, f, tranb="T")
        if info < 0:
            raise ValueError(f"?TRSYL: illegal value in argument {-info}")
        y *= scale
        out.append(u.dot(y).dot(u.T) * d[:, None] * d[None, :])
    return out, float(np.max(np.diag(r))) if r.size else -np.inf


def solve_lyapunov(A: NDArray, C: NDArray) -> NDArray[np.float64]:
    """Solve ``A X + X A' = C`` (balanced, see :func:`lyapunov_many`)."""
    return lyapunov_many(A, [C])[0][0]


def closed_loop_gramians(plant: Plant, K: NDArray, Q: NDArray, R: NDArray, names=None) -> dict[str, NDArray]:
    """``X`` per index with ``int_0^inf w'Ww dt = x0' X x0`` for ``V = -K x`` (no saturation).

    Solves ``Acl' X + X Acl + L' W L = 0`` with ``Acl = A - B K`` and ``L = [I; -K]``,
    all forms with one Schur decomposition of ``Acl'``.
    """
    forms = {k: W for k, W in quadratic_forms(plant, Q, R).items() if names is None or k in names}
    return loop_gramians(plant.A - plant.B @ K, K, forms)


def loop_gramians(Acl: NDArray, K: NDArray, forms: dict[str, NDArray]) -> dict[str, NDArray]:
    """``X`` per form ``W`` over ``w = [z; V]`` with ``int_0^inf w'Ww dt = z0' X z0`` along
    ``z' = Acl z``, ``V = -K z``: any linear loop (a plant under state feedback, or a plant and its
    compensator, :func:`~.augmented.augmented_gramians`)."""
    L = np.vstack([np.eye(Acl.shape[0]), -K])
    sols, max_real = lyapunov_many(Acl.T, [-(L.T @ W @ L) for W in forms.values()])
    if max_real >= 0:
        raise ValueError("closed loop is not asymptotically stable: the indices are infinite")
    return {name: 0.5 * (X + X.T) for name, X in zip(forms, sols)}
