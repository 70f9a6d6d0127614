"""Undamped normal modes of ``M q'' + K q = 0``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

__all__ = ["Modes", "normal_modes"]


@dataclass(frozen=True)
class Modes:
    """Natural frequencies and mass-normalised shapes.

    Attributes
    ----------
    omega : ndarray
        Natural circular frequencies (rad/s), ascending.
    shapes : ndarray, shape ``(n_dof, n_modes)``
        Mass-normalised mode shapes, ``shapes.T @ M @ shapes = I``.
    """

    omega: NDArray[np.float64]
    shapes: NDArray[np.float64]

    @property
    def frequencies_hz(self) -> NDArray[np.float64]:
        """Natural frequencies (Hz)."""
        return self.omega / (2 * np.pi)


def normal_modes(M: NDArray[np.float64], K: NDArray[np.float64]) -> Modes:
    """Solve ``K phi = omega^2 M phi`` for symmetric ``K >= 0`` and ``M > 0``."""
    M = np.asarray(M, dtype=float)
    K = np.asarray(K, dtype=float)
    try:
        lam, phi = sla.eigh(K, M)
    except np.linalg.LinAlgError as exc:  # M not positive definite
        raise ValueError(f"mass matrix is not positive definite: {exc}") from None
    lam = np.clip(lam, 0.0, None)  # rigid-body modes come out as tiny negatives
    return Modes(omega=np.sqrt(lam), shapes=phi)
