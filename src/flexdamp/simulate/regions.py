"""Exact propagators of the saturated closed loop, one per saturation pattern.

With ``V = sat(-K x)`` the loop is affine in each *region* (each motor either
linear, or saturated at ``+V_max`` / ``-V_max``). In augmented coordinates
``z = [x; 1]`` a region is ``z' = Ahat z``, so a step of length ``tau`` is exactly
``z(tau) = expm(Ahat tau) z0`` and any quadratic index over the step is exactly
``z0' X(tau) z0`` with ``X(tau) = int_0^tau expm(Ahat' t) W expm(Ahat t) dt``.

Steps come in dyadic levels ``h_j = h 2^-j``. ``X`` is built from the finest
level up by doubling, ``X(2 tau) = X(tau) + Phi(tau)' X(tau) Phi(tau)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

__all__ = ["Region", "RegionCache"]

_DIRECT = 4  # levels between direct exponentials (3 squarings: error <= ~8 eps ||Phi||)


@dataclass
class Region:
    """One saturation pattern: ``pattern[i]`` is 0 (linear), +1 or -1 (saturated)."""

    pattern: tuple[int, ...]
    Ahat: NDArray[np.float64]
    L: NDArray[np.float64]  # w = [x; V] = L z
    probe: NDArray[np.float64]  # z -> [u_cmd, du_cmd/dt, V, i, dV/dt, di/dt]
    Wz: NDArray[np.float64]  # (k, n+1, n+1) forms in z
    h: float
    levels: int
    _phi: dict[int, NDArray[np.float64]] = field(default_factory=dict)
    _X: dict[int, NDArray[np.float64]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        p = np.array(self.pattern, dtype=int)
        self.saturated = p != 0
        self.any_saturated = bool(self.saturated.any())

    def phi(self, j: int) -> NDArray[np.float64]:
        """``expm(Ahat h 2^-j)``: directly every ``_DIRECT`` levels, by squaring in between
        (each squaring can double the relative error, so never more than ``_DIRECT - 1`` in a row)."""
        if j not in self._phi:
            if (self.levels - j) % _DIRECT == 0:
                self._phi[j] = sla.expm(self.Ahat * (self.h * 2.0**-j))
            else:
                P = self.phi(j + 1)
                self._phi[j] = P @ P
        return self._phi[j]

    def X(self, j: int) -> NDArray[np.float64]:
        """Stacked ``(k*(n+1), n+1)`` integral matrices of every form over a level-``j`` step."""
        if j not in self._X:
            if j == self.levels:
                tau = self.h * 2.0**-j
                AW = np.matmul(self.Ahat.T, self.Wz)  # Ahat' W
                X = self.Wz * tau + 0.5 * tau**2 * (AW + AW.transpose(0, 2, 1))
            else:
                Xf = self.X(j + 1).reshape(self.Wz.shape)
                P = self.phi(j + 1)
                X = Xf + np.matmul(P.T, np.matmul(Xf, P))
            self._X[j] = X.reshape(-1, self.Wz.shape[2])
        return self._X[j]

    def X_forms(self, j: int, forms: slice) -> NDArray[np.float64]:
        """``(p, n+1, n+1)`` view of the integral matrices of the forms ``forms`` at level ``j``."""
        n1 = self.Wz.shape[2]
        return self.X(j).reshape(-1, n1, n1)[forms]


class RegionCache:
    """Builds and keeps the regions a run visits.

    Parameters
    ----------
    A, B, K : ndarray
        Plant and gain; ``V_cmd = -K x``.
    V_max : ndarray
        Limit per motor (``inf`` for none).
    forms : dict of ndarray
        Quadratic forms over ``w = [x; V]`` (see :func:`flexdamp.plant.quadratic_forms`).
    current : ndarray ``(m, n+m)``
        Armature current ``i = G w``.
    h : float
        Base step (s); ``levels`` finer dyadic levels below it.
    """

    def __init__(self, A, B, K, V_max, forms, current, h: float, levels: int):
        self.A, self.B, self.K = A, B, K
        self.V_max = np.asarray(V_max, dtype=float)
        self.names = list(forms)
        self.W = np.array([forms[k] for k in self.names])
        self.G = current
        self.h, self.levels = h, levels
        self.n, self.m = B.shape
        self._regions: dict[tuple[int, ...], Region] = {}

    def classify(self, u_cmd: NDArray[np.float64]) -> tuple[int, ...]:
        vm = self.V_max
        return tuple((1 if u > 0 else -1) if abs(u) > v else 0 for u, v in zip(u_cmd.tolist(), vm.tolist()))

    def __getitem__(self, pattern: tuple[int, ...]) -> Region:
        if pattern not in self._regions:
            self._regions[pattern] = self._build(pattern)
        return self._regions[pattern]

    def _build(self, pattern: tuple[int, ...]) -> Region:
        n, m = self.n, self.m
        p = np.array(pattern)
        lin = np.diag((p == 0).astype(float))
        c = np.where(p == 0, 0.0, p * np.where(np.isfinite(self.V_max), self.V_max, 0.0))
        Ahat = np.zeros((n + 1, n + 1))
        Ahat[:n, :n] = self.A - self.B @ lin @ self.K
        Ahat[:n, n] = self.B @ c
        L = np.zeros((n + m, n + 1))
        L[:n, :n] = np.eye(n)
        L[n:, :n] = -lin @ self.K
        L[n:, n] = c
        cmd = np.hstack([-self.K, np.zeros((m, 1))])
        rows = [cmd, cmd @ Ahat, L[n:], self.G @ L, L[n:] @ Ahat, self.G @ L @ Ahat]
        Wz = np.matmul(L.T, np.matmul(self.W, L))  # L' W_k L for every form k
        return Region(pattern, Ahat, L, np.vstack(rows), Wz, self.h, self.levels)

    @property
    def visited(self) -> list[tuple[int, ...]]:
        return list(self._regions)
