"""A region's exact integrals of the quadratic forms over a step: integral matrices and Gauss nodes.

Over a level-``j`` step from ``z`` a form's integral is ``z' X_j z``, ``X_j = int_0^h_j
expm(Ahat' t) M expm(Ahat t) dt`` (``M = L'WL``). ``X`` starts from its Taylor series at the
coarsest level with ``||Ahat||_1 tau <= 1`` (the norm of the balanced matrix) and is doubled up
from there, ``X(2 tau) = X(tau) + Phi(tau)' X(tau) Phi(tau)``, and kept packed (upper triangle).
The engine never builds the state forms' ``X``: it adds up the Gram matrices of the steps'
starts and integrates them once per region at the end (``defer``, :mod:`.gram`).

The electrical indices (motor powers ``V i``, copper loss ``R_a i^2``) are *output forms*: the
current is a small difference of large terms, which ``z' X z`` loses (measured on a 206-state
model: 1e-4 of ``J_R`` per step once the state has decayed). Over a step short enough
(``||Ahat|| tau <= 4``; on small models, where ``X`` is cheap, ``<= 1``) they are integrated from
the values of ``y = [V; i]`` at Gauss nodes instead, ``y = C(s) z`` with node rows ``C(s)`` from
the series of the outputs (1e-11 on the same steps); on large models a step up to 4 times
longer is as many panels, each with that rule (a composite rule).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from . import kernels

if TYPE_CHECKING:
    from .regions import Region

__all__ = ["Integrals", "terms_for"]

_NODE_THETA = 4.0  # longest panel (in 1/||Ahat||_1) whose output forms come from one Gauss rule
_PANELS = 4  # a longer step (large models) is up to this many panels, a composite rule
_TRUNC = 1e-17


def _gauss(k: int) -> tuple[NDArray, NDArray]:
    x, w = np.polynomial.legendre.leggauss(k)
    return (x + 1) / 2, w / 2


# 8 up to theta = 1, 16 up to 4 (relative error about (2 theta)^(2k) (k!)^4 / ((2k+1) (2k!)^3): 1e-18, 3e-26)
_RULES = ((1.0, _gauss(8)), (_NODE_THETA, _gauss(16)))


def terms_for(theta: float) -> int:
    """Smallest ``K`` with ``theta^(K+1)/(K+1)! e^theta <= 1e-17``: the Taylor series of
    ``expm(A s)`` over ``||A|| s <= theta`` cut after ``K`` terms errs by at most that."""
    K, term = 0, theta * math.exp(theta)
    while term > _TRUNC:
        K += 1
        term *= theta / (K + 1)
    return K


class Integrals:
    """Every form's integral over steps of one region (in the order of ``region.forms.names``)."""

    def __init__(self, region: Region):
        self.region, self.flow, self.grams, self.forms = region, region.flow, region.grams, region.forms
        self.pattern, self.store = region.pattern, region.store
        self.iu = kernels.packing(region.Ahat.shape[0])[0]
        # a small model's X costs less than 16 nodes a step (measured: 4 % of a 22-state run)
        node_theta, max_panels = (1.0, 1) if region.small else (_NODE_THETA, _PANELS)
        # the coarsest level one Gauss rule integrates, and the coarsest whose output forms still
        # come from Gauss nodes (as panels of that rule: :meth:`uses_nodes`)
        self.panel_level = math.ceil(math.log2(max(region.balanced_norm * region.h, 1e-300) / node_theta))
        self.coarsest_node_level = self.panel_level - int(math.log2(max_panels))

    def series_terms(self, j: int) -> tuple[float, int]:
        """The step ``tau`` (s) of level ``j`` and the number ``K`` of terms after ``T_0`` of the
        integrals' Taylor series there (see :meth:`_finest`; also :mod:`.gram`)."""
        tau = self.region.h * 2.0**-j
        theta2 = 2 * self.region.balanced_norm * tau
        K, rest = 0, theta2 * math.exp(theta2)
        while rest > _TRUNC:
            K += 1
            rest *= theta2 / (K + 2)
        return tau, K

    def packed(self, j: int, group: str = "X") -> NDArray[np.float64]:
        """``(k, (n+1)(n+2)/2)`` upper triangles of the integrals over a level-``j`` step of the
        forms of ``group``: ``"X"`` the state forms, ``"Xo"`` the output forms (for steps too
        long for their Gauss nodes).

        Doubled from the nearest finer level still in the store, else from the Taylor
        series (:meth:`_finest`); only requested levels are kept, not the ones in between
        (a large model asks for the base level alone, and keeping the chain cost it rebuilds).
        """
        key = (self.pattern, group, j)
        X = self.store.get(key)
        if X is None:
            start = min(self.region.levels, self.region.series_level)
            level = next((k for k in range(j + 1, start + 1) if (self.pattern, group, k) in self.store), None)
            if level is not None:
                full = self._unpack(self.store.get((self.pattern, group, level)))
            else:
                level = max(j, start)
                full = self._finest(level, self.forms.W[self.forms.mat_idx if group == "X" else self.forms.out_idx])
            for P in self.flow.chain(level, j + 1):
                full = full + np.matmul(P.T, np.matmul(full, P))
            X = self.store.put(key, np.ascontiguousarray(full[:, self.iu[0], self.iu[1]]))
        return X

    def _unpack(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        n1 = self.region.Ahat.shape[0]
        out = np.empty((X.shape[0], n1, n1))
        out[:, self.iu[0], self.iu[1]] = X
        out[:, self.iu[1], self.iu[0]] = X
        return out

    def _finest(self, j: int, W: NDArray[np.float64]) -> NDArray[np.float64]:
        """Integrals over a level-``j`` step: their Taylor series at the coarsest level with
        ``theta = ||Ahat||_1 tau <= 1`` (balanced), doubled up to ``j`` (not stored).

        ``X(tau) = sum_k T_k`` with ``T_0 = tau M``, ``T_k = tau (Ahat' T_(k-1) + T_(k-1) Ahat) / (k+1)``
        (``M = L'WL``), so ``||T_k|| <= tau ||M|| (2 theta)^k / (k+1)!``: cut where the rest is below
        1e-17 of the first term."""
        r = self.region
        top = max(j, r.series_level)
        tau, K = self.series_terms(top)
        T = tau * np.matmul(r.L.T, np.matmul(W, r.L))  # tau L' W_k L: the forms in z
        full = T
        for k in range(1, K + 1):
            TA = np.matmul(T, r.Ahat)
            T = (tau / (k + 1)) * (TA + TA.transpose(0, 2, 1))
            full = full + T
        for P in self.flow.chain(top, j + 1):
            full = full + np.matmul(P.T, np.matmul(full, P))
        return full

    def full_kept(self, j: int) -> NDArray[np.float64]:
        """``(p, n+1, n+1)`` integral matrices of the output forms over a level-``j`` step, kept in
        the store (their per-step values in blocks of steps too long for Gauss nodes)."""
        key = (self.pattern, "Xofull", j)
        X = self.store.get(key)
        return X if X is not None else self.store.put(key, self._unpack(self.packed(j, "Xo")))

    def uses_nodes(self, j: int) -> bool:
        """Are the output forms of a level-``j`` step integrated from Gauss nodes?"""
        return bool(self.forms.out_idx.size) and j >= self.coarsest_node_level

    def node_rows(self, j: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(nodes * 2m, n+1)``: ``y = [V; i]`` at the Gauss nodes of a level-``j`` step from its
        start (from the outputs' Taylor series), and the nodes' weights (summing to 1).

        A step longer than one rule reaches is ``2^c`` equal panels, each with the rule of the
        panel level: panel ``p``'s rows are the first panel's times ``phi(j + c)^p``."""
        r = self.region
        key = (self.pattern, "nodes", j)
        C = self.store.get(key)
        c = max(0, self.panel_level - j)
        if c:
            C1, w1 = self.node_rows(j + c)
            if C is None:
                rows, P = [C1], self.flow.phi(j + c)
                for _ in range(2**c - 1):
                    rows.append(rows[-1] @ P)
                C = self.store.put(key, np.vstack(rows))
            return C, np.tile(w1, 2**c) / 2**c
        tau = r.h * 2.0**-j
        theta = r.balanced_norm * tau
        nodes, weights = next(rule for top, rule in _RULES if theta <= top)
        if C is None:
            K = terms_for(theta)
            T = np.empty((K + 1, 2 * r.m, r.Ahat.shape[0]))  # outputs' series: C A^k / k!
            T[0] = r.probe[r.layout.outputs]
            for k in range(K):
                T[k + 1] = (T[k] @ r.Ahat) / (k + 1)
            coef = (tau * nodes[:, None]) ** np.arange(K + 1)
            C = self.store.put(key, np.einsum("gk,kcn->gcn", coef, T).reshape(-1, T.shape[2]))
        return C, weights

    def _by_nodes(self, j: int, Z: NDArray[np.float64]) -> NDArray[np.float64]:
        """Every output form's integral over a level-``j`` step from each row of ``Z``: ``(rows, p)``,
        by Gauss quadrature of ``y'Sy`` (:meth:`uses_nodes` must hold)."""
        C, weights = self.node_rows(j)
        Y = (Z @ C.T).reshape(Z.shape[0], weights.size, 2 * self.region.m)
        M = np.matmul((Y * weights[:, None]).transpose(0, 2, 1), Y)  # (rows, 2m, 2m): int y y'
        return (self.region.h * 2.0**-j) * (M.reshape(Z.shape[0], -1) @ self.forms.S_flat)

    def step(self, j: int, z: NDArray[np.float64], defer: bool = False) -> NDArray[np.float64]:
        """``(k,)``: every form's integral over a level-``j`` step from ``z`` (with ``defer``, the
        state forms' Gram matrix is added up instead, :mod:`.gram`, and their entries are zero)."""
        mat_idx, out_idx = self.forms.mat_idx, self.forms.out_idx
        out = np.empty(len(self.forms.W))
        nodes = self.uses_nodes(j)
        if (mat_idx.size and not defer) or (out_idx.size and not nodes):  # an X path
            zz = kernels.packed_outer(z)
        if mat_idx.size and defer:
            self.grams.add(j, np.outer(z, z))
            out[mat_idx] = 0.0
        elif mat_idx.size:
            out[mat_idx] = self.packed(j) @ zz
        if out_idx.size:
            out[out_idx] = self._by_nodes(j, z[None])[0] if nodes else self.packed(j, "Xo") @ zz
        return out

    def outputs(self, j: int, Z: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(rows, k)``: the output forms' integrals over a level-``j`` step from each row of ``Z``
        (the other forms' columns are zero)."""
        out_idx = self.forms.out_idx
        out = np.zeros((Z.shape[0], len(self.forms.W)))
        if out_idx.size:
            if self.uses_nodes(j):
                out[:, out_idx] = self._by_nodes(j, Z)
            else:
                out[:, out_idx] = np.sum(np.matmul(Z, self.full_kept(j)) * Z, axis=2).T
        return out

    def block(self, j: int, Z: NDArray[np.float64], per_row: bool = False, defer: bool = False):
        """Every form's integral summed over level-``j`` steps from the rows of ``Z`` ``(k,)``, and
        (if ``per_row``) the output forms' value on each step (:meth:`outputs`).

        The state forms come from the Gram matrix of the rows,
        ``sum_i z_i' X z_i = <X, sum_i z_i z_i'>`` (with ``defer``, it is added up for the end of
        the run, :mod:`.gram`, and their totals are zero here)."""
        mat_idx, out_idx = self.forms.mat_idx, self.forms.out_idx
        totals = np.empty(len(self.forms.W))
        nodes = self.uses_nodes(j)
        if mat_idx.size and defer:
            self.grams.add(j, Z.T @ Z)
            totals[mat_idx] = 0.0
        if (mat_idx.size and not defer) or not nodes:
            g = kernels.gram_packed(Z)
            if mat_idx.size and not defer:
                totals[mat_idx] = self.packed(j) @ g
        rows = self.outputs(j, Z) if (per_row or nodes) and out_idx.size else None
        if out_idx.size:
            totals[out_idx] = rows[:, out_idx].sum(axis=0) if nodes else self.packed(j, "Xo") @ g
        return totals, rows
