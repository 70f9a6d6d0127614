"""The state forms of a run, integrated once per region at its end from Gram matrices.

Over a level-``j`` step from ``z`` a state form's integral is ``z' X_j z = <X_j, z z'>``, so over
all of a run's steps of one region and level it is ``<X_j, G_j>`` with ``G_j = sum z z'``: the
engine adds up ``G_j`` (:meth:`.Region.add_gram`) and the integral matrices ``X_j`` are never
built. The doubling ``X_j = X_(j+1) + Phi' X_(j+1) Phi`` (``Phi`` the level-``j+1`` propagator)
moves ``G`` instead: ``<X_j, G> = <X_(j+1), G + Phi G Phi'>``, level by level down to the
series level (``||Ahat||_1 tau <= 1``), where ``X = sum_k T_k`` with
``T_k = tau/(k+1) (T_(k-1) Ahat + Ahat' T_(k-1))`` gives ``<X, G> = <T_0, sum_k G_k>``,
``G_k = tau/(k+1) (Ahat G_(k-1) + G_(k-1) Ahat')``. That is one ``n x n`` product per term for
every form at once (instead of one per form), and per region instead of per level visited.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["deferred_totals"]

def _series_total(region, j: int, G: NDArray[np.float64]) -> NDArray[np.float64]:
    """``<X_j, G>`` for every state form, from the series at level ``j`` (``||Ahat|| tau <= 1``)."""
    tau, K = region.integral_series(j)  # the terms Region._finest takes
    acc, Gk = G.copy(), G
    for k in range(1, K + 1):
        H = region.Ahat @ Gk
        Gk = (tau / (k + 1)) * (H + H.T)
        acc += Gk
    # <T_0, acc> with T_0 = tau L' W L: <W, L acc L'> for every form from one product
    return tau * np.einsum("fij,ij->f", region.W_mat, region.L @ acc @ region.L.T)


def deferred_totals(region) -> NDArray[np.float64]:
    """Every state form's integral over the steps whose Gram matrices ``region.grams`` holds
    (per level), in the order of ``region.mat_idx``."""
    out = np.zeros(region.mat_idx.size)
    if not region.grams or not region.mat_idx.size:
        return out
    start = min(region.levels, region._series_level)
    for j in [j for j in region.grams if j > start]:  # fine enough for the series itself
        out += _series_total(region, j, region.grams[j])
    lo = min(region.grams)
    if lo <= start:  # pushed down level by level to the series level
        phis = list(region._chain(start, lo + 1))[::-1]  # phi(lo + 1), ..., phi(start)
        G = np.zeros_like(region.grams[lo])
        for j, P in zip(range(lo, start), phis):
            if j in region.grams:
                G += region.grams[j]
            PG = P @ G
            G = G + PG @ P.T
        if start in region.grams:
            G += region.grams[start]
        out += _series_total(region, start, 0.5 * (G + G.T))
    return out
