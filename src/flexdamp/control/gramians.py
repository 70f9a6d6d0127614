"""Integrals of quadratic forms along the unsaturated closed loop (Lyapunov equations)."""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from ..plant import Plant, quadratic_forms

__all__ = ["closed_loop_gramians"]


def closed_loop_gramians(plant: Plant, K: NDArray, Q: NDArray, R: NDArray, names=None) -> dict[str, NDArray]:
    """``X`` per index with ``int_0^inf w'Ww dt = x0' X x0`` for ``V = -K x`` (no saturation).

    Solves ``Acl' X + X Acl + L' W L = 0`` with ``Acl = A - B K`` and ``L = [I; -K]``.
    """
    Acl = plant.A - plant.B @ K
    if np.max(np.linalg.eigvals(Acl).real) >= 0:
        raise ValueError("closed loop is not asymptotically stable: the indices are infinite")
    L = np.vstack([np.eye(plant.n_states), -K])
    out = {}
    for name, W in quadratic_forms(plant, Q, R).items():
        if names is not None and name not in names:
            continue
        X = sla.solve_continuous_lyapunov(Acl.T, -(L.T @ W @ L))
        out[name] = 0.5 * (X + X.T)
    return out
