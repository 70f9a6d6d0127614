"""A region's exact propagators ``Phi_j = expm(Ahat h 2^-j)``, per dyadic level, and blocks of states.

A step of level ``j`` is ``z(t + h_j) = Phi_j z(t)``. ``Phi_j`` comes from ``expm`` every
``_DIRECT`` levels and by squaring in between (each squaring can double the relative error, so
never more than ``_DIRECT - 1`` in a row), and by squaring wherever ``expm`` would itself scale
and square (``||Ahat|| h_j`` above its Pade range). ``expm`` runs on the balanced matrix: it picks
its squarings from the norm, and ``||Ahat||`` is dominated by a few badly scaled entries (the
power-of-two scaling itself is exact).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from . import kernels

if TYPE_CHECKING:
    from .regions import Region

__all__ = ["Propagators", "block_states"]

_DIRECT = 4  # levels between direct exponentials (3 squarings: error <= ~8 eps ||Phi||)
_PADE_THETA = 5.37  # ||A||_1 up to which expm needs no squaring (Higham's theta_13)


class Propagators:
    """The propagators of one region, kept in the run's store under ``(pattern, kind, level)``."""

    def __init__(self, region: Region):
        self.pattern, self.store, self.small = region.pattern, region.store, region.small
        self.Ahat, self.scale, self.norm = region.Ahat, region.scale, region.balanced_norm
        self.h, self.levels = region.h, region.levels

    def phi(self, j: int) -> NDArray[np.float64]:
        """``Phi_j = expm(Ahat h 2^-j)``, kept."""
        key = (self.pattern, "phi", j)
        P = self.store.get(key)
        return P if P is not None else self.store.put(key, self._value(j))

    def _direct(self, j: int) -> bool:
        return (self.levels - j) % _DIRECT == 0 and self.norm * self.h * 2.0**-j <= _PADE_THETA

    def _expm(self, j: int) -> NDArray[np.float64]:
        d = self.scale
        return sla.expm(self.Ahat / d[:, None] * d[None, :] * (self.h * 2.0**-j)) * d[:, None] / d[None, :]

    def _value(self, j: int) -> NDArray[np.float64]:
        """:meth:`phi` without storing what it builds (unless stored already)."""
        P = self.store.get((self.pattern, "phi", j))
        if P is not None:
            return P
        if self._direct(j):
            return self._expm(j)
        P = self._value(j + 1)
        return P @ P

    def chain(self, hi: int, lo: int):
        """``Phi_k`` for ``k = hi, hi-1, ..., lo``, the same as :meth:`phi` gives. On a large model
        the ones not stored are not stored: there the fine levels of the integrals' doubling
        chain serve only it (its fine steps are Taylor pieces), and would fill the store."""
        if self.small:
            yield from (self.phi(k) for k in range(hi, lo - 1, -1))
            return
        P = None
        for k in range(hi, lo - 1, -1):
            stored = self.store.get((self.pattern, "phi", k))
            if stored is not None:
                P = stored
            elif P is None:
                P = self._value(k)
            else:
                P = self._expm(k) if self._direct(k) else P @ P
            yield P

    def doubling(self, j: int, layers: int) -> NDArray[np.float64]:
        """``(layers, n+1, n+1)``: ``Phi_(j-k).T`` for ``k < layers`` (a block's doubling, for the
        compiled kernel; small models only, where keeping the stack costs little)."""
        key = (self.pattern, "doubling", j)
        D = self.store.get(key)
        if D is None or D.shape[0] < layers:  # one stack per level, grown as blocks grow
            D = self.store.put(key, np.ascontiguousarray(np.stack([self.phi(j - k).T for k in range(layers)])))
        return D[:layers]

    def series(self, K: int) -> NDArray[np.float64]:
        """``(K+1, n+1, n+1)``: ``Ahat^k / k!`` (the Taylor pieces' terms on small models; the
        pieces always ask for the same ``K``)."""
        key = (self.pattern, "series", K)
        S = self.store.get(key)
        if S is None:
            S = np.empty((K + 1,) + self.Ahat.shape)
            S[0] = np.eye(self.Ahat.shape[0])
            for k in range(K):
                S[k + 1] = (self.Ahat @ S[k]) / (k + 1)
            self.store.put(key, S)
        return S


def block_states(region: Region, z: NDArray[np.float64], steps: int, level: int) -> NDArray[np.float64]:
    """``steps + 1`` states from ``z`` by repeated level-``level`` steps, shape ``(steps+1, n+1)``.

    Built by doubling: the states ``2^k .. 2^(k+1)-1`` are the first ``2^k`` advanced by one step
    of ``2^k`` times the length (level ``level - k``), so a block costs ``log2(steps)`` matrix
    products instead of ``steps`` matrix-vector ones.
    """
    layers = steps.bit_length()
    if region.small and kernels.COMPILED:  # the compiled loop takes the kept stack (small models only)
        return kernels.block_states(z, region.flow.doubling(level, layers), steps)
    return kernels.NUMPY.block_states(z, [region.flow.phi(level - k).T for k in range(layers)], steps)
