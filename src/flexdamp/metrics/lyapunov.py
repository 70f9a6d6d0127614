"""Exact indices of the unsaturated closed loop, without simulation."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .gramians import BalancedSchur, closed_loop_gramians, lyapunov_many
from ..actuators.motor import armature_current
from ..plant import Plant

__all__ = ["lyapunov_indices", "fast_indices", "state_integral"]


def lyapunov_indices(plant: Plant, K: NDArray, x0: NDArray, Q: NDArray, R: NDArray) -> dict[str, float]:
    """``J, J_P`` (net), ``J_D, J_R`` and per-motor ``P{k}`` from ``x0' X x0``, integrated to infinity."""
    x0 = np.asarray(x0, dtype=float)
    vals = {name: float(x0 @ X @ x0) for name, X in closed_loop_gramians(plant, K, Q, R).items()}
    bad = [name for name, v in vals.items() if not np.isfinite(v)]
    if bad:
        raise ArithmeticError(f"index {bad[0]} is not finite")
    return vals


def state_integral(Acl: NDArray, x0: NDArray, schur: BalancedSchur | None = None) -> NDArray[np.float64]:
    """``Y = int_0^inf x x' dt`` for ``x' = Acl x``, ``x(0) = x0`` (``Acl`` Hurwitz); ``schur``: a
    :class:`~.gramians.BalancedSchur` of ``Acl`` already at hand (used only if it is of this ``Acl``)."""
    # the Schur form the solve needs also gives the eigenvalues' real parts (its diagonal)
    (Y,), max_real = lyapunov_many(Acl, [-np.outer(x0, x0)], schur)
    if max_real >= 0:
        raise ValueError("closed loop is not asymptotically stable: the indices are infinite")
    return 0.5 * (Y + Y.T)


def fast_indices(plant: Plant, K: NDArray, x0: NDArray, Q: NDArray, R: NDArray, *,
                 schur: BalancedSchur | None = None) -> dict[str, float]:
    """Like :func:`lyapunov_indices` with ONE Lyapunov solve, for searches and sweeps.

    Uses ``Y = int x x' dt``; power-type indices (``J_P``, ``J_R``) carry a relative
    error near 1e-6 on the study's stiff motor plants (currents are small differences
    of large terms), the others near round-off. On large models use
    :func:`lyapunov_indices`: against a 25-digit solution, a 206-state beam's ``J_P`` and
    ``J_R`` from ``Y`` are off by 1e-3 and 1e-1 (mode-1 start), from the per-index
    Lyapunov matrices by 8e-6 and 7e-4.

    Parameters
    ----------
    plant : Plant
    K : ndarray
        Gain, ``V = -K x`` (no saturation).
    x0 : ndarray
        Initial state.
    Q, R : ndarray
        Weights of the reported ``J``.
    schur : BalancedSchur, optional
        The closed loop's Schur form when the caller has it (``LQRDesign.closed_loop_schur`` of
        :func:`flexdamp.control.design_fast`); ignored unless its matrix is ``A - B K`` exactly.
    """
    x0 = np.asarray(x0, dtype=float)
    Y = state_integral(plant.A - plant.B @ K, x0, schur)
    # rows of voltage and current as functions of x, formed before the quadratic form
    # (V and the back-emf nearly cancel in i: expanding i'i first would lose digits)
    Vrow = -np.asarray(K)
    Irow = armature_current(Vrow, plant.motor_speed_matrix, plant.K_B[:, None], plant.R_a[:, None])
    VY = Vrow @ Y
    vals = {
        "J": 0.5 * float(np.sum(Q * Y) + np.sum(R * (VY @ Vrow.T))),
        "J_D": float(np.sum(plant.energy_matrix * Y)),
        "J_R": float(np.sum(plant.R_a * np.einsum("ki,ij,kj->k", Irow, Y, Irow))),
    }
    power = np.einsum("ki,ki->k", VY, Irow)
    for k, p in enumerate(power):
        vals[f"P{k}"] = float(p)
    vals["J_P"] = float(power.sum())
    bad = [name for name, v in vals.items() if not np.isfinite(v)]
    if bad:
        raise ArithmeticError(f"index {bad[0]} is not finite")
    return vals
