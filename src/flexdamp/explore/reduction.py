"""How much a modal reduction changes each index: the full and the reduced model side by side."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ..control import lqr
from ..metrics import lyapunov_indices
from ..plant import Plant, ReducedPlant
from ..simulate import simulate

__all__ = ["index_changes"]


def index_changes(
    plant: Plant,
    reduced: ReducedPlant,
    x0: ArrayLike,
    *,
    Q: float | ArrayLike = 1e4,
    R: float | ArrayLike = 1.0,
    saturated: bool = True,
    **simulate_options,
) -> dict[str, dict[str, float]]:
    """Each index of the full and the reduced model from the same initial state.

    Each model gets its own LQR design with the same physical weights (``Q`` of the
    full state, mapped by :meth:`ReducedPlant.weight`); ``x0`` is a full-model state
    (projected onto the reduced basis). ``saturated``: simulate with the motors'
    voltage limits (indices only), else the exact unsaturated (Lyapunov) indices.

    Returns
    -------
    dict
        ``{index: {"full": ..., "reduced": ..., "relative_change": ...}}`` for
        ``J``, ``J_P`` (net), ``J_D``, ``J_R``.
    """
    x0 = np.asarray(x0, dtype=float)
    xr = reduced.reduce_state(x0)
    Qr = reduced.weight(Q)
    full_design = lqr(plant.A, plant.B, Q, R)
    red_design = lqr(reduced.A, reduced.B, Qr, R)
    if saturated:
        options = {"power_split": False, **simulate_options}
        f = simulate(plant, full_design, x0, **options).indices
        r = simulate(reduced, red_design, xr, **options).indices
        vals = [(k, getattr(f, a), getattr(r, a)) for k, a in (("J", "J"), ("J_P", "J_P_net"), ("J_D", "J_D"), ("J_R", "J_R"))]
    else:
        f = lyapunov_indices(plant, full_design.K, x0, full_design.Q, full_design.R)
        r = lyapunov_indices(reduced, red_design.K, xr, red_design.Q, red_design.R)
        vals = [(k, f[k], r[k]) for k in ("J", "J_P", "J_D", "J_R")]
    return {
        k: {"full": float(a), "reduced": float(b), "relative_change": float((b - a) / a) if a != 0 else float(b - a)}
        for k, a, b in vals
    }
