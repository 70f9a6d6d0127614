"""Exact indices of the unsaturated closed loop, without simulation."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ..control.gramians import closed_loop_gramians
from ..plant import Plant

__all__ = ["lyapunov_indices"]


def lyapunov_indices(plant: Plant, K: NDArray, x0: NDArray, Q: NDArray, R: NDArray) -> dict[str, float]:
    """``J, J_P`` (net), ``J_D, J_R`` and per-motor ``P{k}`` from ``x0' X x0``, integrated to infinity."""
    x0 = np.asarray(x0, dtype=float)
    vals = {name: float(x0 @ X @ x0) for name, X in closed_loop_gramians(plant, K, Q, R).items()}
    bad = [name for name, v in vals.items() if not np.isfinite(v)]
    if bad:
        raise ArithmeticError(f"index {bad[0]} is not finite")
    return vals
