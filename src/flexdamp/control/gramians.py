"""Integrals of quadratic forms along the unsaturated closed loop (Lyapunov equations)."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from ..plant import Plant, quadratic_forms

__all__ = ["closed_loop_gramians", "lyapunov_many"]


def lyapunov_many(A: NDArray, Cs: list[NDArray]) -> tuple[list[NDArray], float]:
    """Solve ``A X + X A' = C`` for every ``C`` in ``Cs`` with one Schur form of ``A``.

    The same steps as :func:`scipy.linalg.solve_continuous_lyapunov` (real Schur
    form, ``trsyl``), so each solution is the one SciPy returns, but the
    ``O(n^3)`` Schur decomposition is done once instead of once per form.

    Returns
    -------
    solutions : list of ndarray
    max_real : float
        Largest real part of the eigenvalues of ``A`` (the diagonal of LAPACK's
        standardised real Schur form).
    """
    r, u = sla.schur(A, output="real")
    trsyl = sla.get_lapack_funcs("trsyl", (r,))
    out = []
    for C in Cs:
        f = u.conj().T.dot(C.dot(u))
        y, scale, info = trsyl(r, r, f, tranb="T")
        if info < 0:
            raise ValueError(f"?TRSYL: illegal value in argument {-info}")
        y *= scale
        out.append(u.dot(y).dot(u.conj().T))
    return out, float(np.max(np.diag(r))) if r.size else -np.inf


def closed_loop_gramians(plant: Plant, K: NDArray, Q: NDArray, R: NDArray, names=None) -> dict[str, NDArray]:
    """``X`` per index with ``int_0^inf w'Ww dt = x0' X x0`` for ``V = -K x`` (no saturation).

    Solves ``Acl' X + X Acl + L' W L = 0`` with ``Acl = A - B K`` and ``L = [I; -K]``,
    all forms with one Schur decomposition of ``Acl'``.
    """
    Acl = plant.A - plant.B @ K
    L = np.vstack([np.eye(plant.n_states), -K])
    forms = {k: W for k, W in quadratic_forms(plant, Q, R).items() if names is None or k in names}
    sols, max_real = lyapunov_many(Acl.T, [-(L.T @ W @ L) for W in forms.values()])
    if max_real >= 0:
        raise ValueError("closed loop is not asymptotically stable: the indices are infinite")
    return {name: 0.5 * (X + X.T) for name, X in zip(forms, sols)}
