"""The state forms of a run, integrated once per region at its end from Gram matrices.

Over a level-``j`` step from ``z`` a state form's integral is ``z' X_j z = <X_j, z z'>``, so over
all of a run's steps of one region and level it is ``<X_j, G_j>`` with ``G_j = sum z z'``: the
engine adds up ``G_j`` (:class:`GramSums`) and the integral matrices ``X_j`` are never
built. The doubling ``X_j = X_(j+1) + Phi' X_(j+1) Phi`` (``Phi`` the level-``j+1`` propagator)
moves ``G`` instead: ``<X_j, G> = <X_(j+1), G + Phi G Phi'>``, level by level down to the
series level (``||Ahat||_1 tau <= 1``), where ``X = sum_k T_k`` with
``T_k = tau/(k+1) (T_(k-1) Ahat + Ahat' T_(k-1))`` gives ``<X, G> = <T_0, sum_k G_k>``,
``G_k = tau/(k+1) (Ahat G_(k-1) + G_(k-1) Ahat')``. That is one ``n x n`` product per term for
every form at once (instead of one per form), and per region instead of per level visited.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .store import MatrixStore

if TYPE_CHECKING:
    from .regions import Region

__all__ = ["GramSums", "deferred_totals"]

_PLAIN_ADDS = 64  # Gram matrices added plainly up to this many times, then compensated


class GramSums:
    """The Gram matrices ``G_j = sum z z'`` of one region's steps' starts, per level ``j``
    (``by_level``), counted against the run's store budget (never evicted)."""

    def __init__(self, store: MatrixStore):
        self.store = store
        self.by_level: dict[int, NDArray[np.float64]] = {}
        self._carry: dict[int, NDArray[np.float64]] = {}  # compensation terms (see add)
        self._adds: dict[int, int] = {}

    def add(self, j: int, G: NDArray[np.float64]) -> None:
        """Add the Gram matrix ``G`` of level-``j`` steps' starts."""
        acc = self.by_level.get(j)
        if acc is None:
            self.by_level[j] = G.copy()
            self.store.pin(G.nbytes)  # within the store's budget, never evicted
            self._adds[j] = 1
            return
        self._adds[j] += 1
        c = self._carry.get(j)
        if c is None and self._adds[j] <= _PLAIN_ADDS:
            acc += G
            return
        if c is None:
            c = self._carry[j] = np.zeros_like(G)
            self.store.pin(G.nbytes)
        # compensated (Kahan) sum past _PLAIN_ADDS adds: <X, G> cancels, and a plain sum's
        # rounding grows with their number (a fixed fine step's millions of steps moved J by 2e-7)
        y = G - c
        t = acc + y
        c[...] = (t - acc) - y
        acc[...] = t


def _series_total(region: Region, j: int, G: NDArray[np.float64]) -> NDArray[np.float64]:
    """``<X_j, G>`` for every state form, from the series at level ``j`` (``||Ahat|| tau <= 1``)."""
    tau, K = region.integrals.series_terms(j)  # the terms the integral matrices take
    acc, Gk = G.copy(), G
    for k in range(1, K + 1):
        H = region.Ahat @ Gk
        Gk = (tau / (k + 1)) * (H + H.T)
        acc += Gk
    # <T_0, acc> with T_0 = tau L' W L: <W, L acc L'> for every form from one product
    return tau * np.einsum("fij,ij->f", region.forms.W_mat, region.L @ acc @ region.L.T)


def deferred_totals(region: Region) -> NDArray[np.float64]:
    """Every state form's integral over the steps whose Gram matrices ``region.grams`` holds
    (per level), in the order of ``region.forms.mat_idx``."""
    grams = region.grams.by_level
    out = np.zeros(region.forms.mat_idx.size)
    if not grams or not region.forms.mat_idx.size:
        return out
    start = min(region.levels, region.series_level)
    for j in [j for j in grams if j > start]:  # fine enough for the series itself
        out += _series_total(region, j, grams[j])
    lo = min(grams)
    if lo <= start:  # pushed down level by level to the series level
        phis = list(region.flow.chain(start, lo + 1))[::-1]  # phi(lo + 1), ..., phi(start)
        G = np.zeros_like(grams[lo])
        for j, P in zip(range(lo, start), phis):
            if j in grams:
                G += grams[j]
            PG = P @ G
            G = G + PG @ P.T
        if start in grams:
            G += grams[start]
        out += _series_total(region, start, 0.5 * (G + G.T))
    return out
