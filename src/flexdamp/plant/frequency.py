"""Disturbances on the beam, frequency response and RMS response to white noise.

A disturbance ``w`` (N or N m) enters as ``M q'' + C q' + K q = F V + d w`` with ``d`` the load
vector of a force or moment at a beam node (:func:`disturbance_input`; virtual work on the
node's absolute displacement or slope). Open loop is ``V = 0``; closed loop ``V = -K x``
unsaturated. Everything here is linear algebra (no time stepping).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from typing import TYPE_CHECKING

from numpy.typing import NDArray

if TYPE_CHECKING:  # annotations only: assembly's Plant.disturbance_input imports this module
    from .assembly import Plant

__all__ = ["disturbance_input", "disturbance_matrix", "frequency_response", "white_noise_rms"]


def disturbance_input(plant: Plant, node: int | str = "tip", kind: str = "force") -> NDArray[np.float64]:
    """Load vector ``d`` over ``q`` of a unit lateral force (N) or moment (N m) at beam ``node``
    (``"tip"``: the last node)."""
    n_e = plant.beam.n_elements
    k = n_e if node == "tip" else node
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 0 <= k <= n_e:
        raise ValueError(f"node: must be a beam node in [0, {n_e}] or 'tip', got {node!r}")
    if kind not in ("force", "moment"):
        raise ValueError(f"kind: must be 'force' or 'moment', got {kind!r}")
    return np.array(plant.nodal_map[2 * int(k) + (kind == "moment")], dtype=float)


def disturbance_matrix(plant: Plant, d: NDArray[np.float64]) -> NDArray[np.float64]:
    """``E`` with ``x' = A x + B V + E w`` for load vector(s) ``d`` ``(n_q,)`` or ``(n_q, k)``."""
    d = np.asarray(d, dtype=float).reshape(plant.n_q, -1)
    return np.vstack([np.zeros_like(d), np.linalg.solve(plant.M, d)])


def _loop(plant: Plant, K: NDArray | None) -> NDArray[np.float64]:
    return plant.A if K is None else plant.A - plant.B @ np.asarray(K, dtype=float)


def frequency_response(plant: Plant, omega: NDArray, d: NDArray, out_row: NDArray | None = None,
                       K: NDArray | None = None) -> NDArray[np.complex128]:
    """``G(j omega) = c (j omega I - A_cl)^-1 E`` at ``omega`` (rad/s): output ``out_row`` over ``q``
    (default the tip deflection, m) per unit disturbance ``d``; ``K=None`` open loop (``V = 0``)."""
    A = _loop(plant, K)
    E = disturbance_matrix(plant, d)[:, 0]
    row = plant.tip_row if out_row is None else np.asarray(out_row, float)
    c = np.concatenate([row, np.zeros(plant.n_q)])
    I = np.eye(A.shape[0])
    return np.array([c @ np.linalg.solve(1j * w * I - A, E) for w in np.asarray(omega, float)])


def white_noise_rms(plant: Plant, d: NDArray, intensity: float = 1.0, out_row: NDArray | None = None,
                    K: NDArray | None = None) -> float:
    """Steady RMS of the output (default the tip deflection, m) under white-noise disturbance of
    intensity ``W`` (``E[w(t) w(s)] = W delta(t - s)``, N^2 s) through ``d``: ``sqrt(c X c')`` with
    ``A X + X A' + E W E' = 0``. With ``W = 1`` it is the H2 norm from ``w`` to the output.
    Needs an asymptotically stable loop (a damped structure open loop, or ``K``)."""
    A = _loop(plant, K)
    if not np.max(np.linalg.eigvals(A).real) < 0:
        raise ValueError("the loop is not asymptotically stable: no steady RMS (add damping or a gain K)")
    E = disturbance_matrix(plant, d)
    X = sla.solve_continuous_lyapunov(A, -float(intensity) * E @ E.T)
    row = plant.tip_row if out_row is None else np.asarray(out_row, float)
    c = np.concatenate([row, np.zeros(plant.n_q)])
    return float(np.sqrt(c @ (0.5 * (X + X.T)) @ c))
