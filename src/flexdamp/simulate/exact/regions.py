"""Exact propagators of the saturated closed loop, one per saturation pattern.

With ``V = sat(-K x)`` the loop is affine in each *region* (each motor either
linear, or saturated at ``+V_max`` / ``-V_max``). In augmented coordinates
``z = [x; 1]`` a region is ``z' = Ahat z``, so a step of length ``tau`` is exactly
``z(tau) = expm(Ahat tau) z0`` and any quadratic index over the step is exactly
``z0' X(tau) z0`` with ``X(tau) = int_0^tau expm(Ahat' t) W expm(Ahat t) dt``.

Steps come in dyadic levels ``h_j = h 2^-j``. ``X`` starts from its Taylor series at the
coarsest level with ``||Ahat||_1 tau <= 1`` (the norm of the balanced matrix) and is doubled
up from there, ``X(2 tau) = X(tau) + Phi(tau)' X(tau) Phi(tau)``, and kept packed (upper
triangle). The exact engine never builds the state forms' ``X``: it adds up the Gram
matrices of the steps' starts and integrates them once per region at the end (:mod:`.gram`).

The electrical indices (motor powers ``V i``, copper loss ``R_a i^2``) are *output
forms*: the current is a small difference of large terms, which ``z' X z`` loses (measured
on a 206-state model: 1e-4 of ``J_R`` per step once the state has decayed). Over a step
short enough (``||Ahat|| tau <= 4``; on small models, where ``X`` is cheap, ``<= 1``) they are
integrated from the values of ``y = [V; i]`` at Gauss nodes instead, ``y = C(s) z`` with
node rows ``C(s)`` from the series of the outputs (1e-11 on the same steps); on large models
a step up to 4 times longer is as many panels, each with that rule (a composite rule).

Propagators and integrals of every region live in one least-recently-used store under a
byte budget (the deferred Gram matrices are counted in it too), so a long run with many
visited regions keeps a bounded memory (an evicted matrix is rebuilt when needed again).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from . import kernels
from .gram import deferred_totals
from .probe import probe_layout
from .store import MatrixStore

__all__ = ["Region", "RegionCache", "MatrixStore", "terms_for"]

_DIRECT = 4  # levels between direct exponentials (3 squarings: error <= ~8 eps ||Phi||)
_SMALL = 64  # a model of fewer states is "small": its n x n matrices are cheap to build and keep
_PADE_THETA = 5.37  # ||A||_1 up to which expm needs no squaring (Higham's theta_13)
_NODE_THETA = 4.0  # longest panel (in 1/||Ahat||_1) whose output forms come from one Gauss rule
_PLAIN_ADDS = 64  # Gram matrices added plainly up to this many times, then compensated
_PANELS = 4  # a longer step (large models) is up to this many panels, a composite rule


def _gauss(k: int) -> tuple[NDArray, NDArray]:
    x, w = np.polynomial.legendre.leggauss(k)
    return (x + 1) / 2, w / 2


# 8 up to theta = 1, 16 up to 4 (relative error about (2 theta)^(2k) (k!)^4 / ((2k+1) (2k!)^3): 1e-18, 3e-26)
_RULES = ((1.0, _gauss(8)), (_NODE_THETA, _gauss(16)))
_TRUNC = 1e-17


def terms_for(theta: float) -> int:
    """Smallest ``K`` with ``theta^(K+1)/(K+1)! e^theta <= 1e-17``: the Taylor series of
    ``expm(A s)`` over ``||A|| s <= theta`` cut after ``K`` terms errs by at most that."""
    K, term = 0, theta * math.exp(theta)
    while term > _TRUNC:
        K += 1
        term *= theta / (K + 1)
    return K


@dataclass(eq=False)
class Region:
    """One saturation pattern: ``pattern[i]`` is 0 (linear), +1 or -1 (saturated)."""

    pattern: tuple[int, ...]
    Ahat: NDArray[np.float64]
    L: NDArray[np.float64]  # w = [x; V] = L z
    probe: NDArray[np.float64]  # z -> [u_cmd, du_cmd/dt, V, i, dV/dt, di/dt, d2V/dt2, d2i/dt2]
    W: NDArray[np.float64]  # (k, n+m, n+m) forms in w
    S: NDArray[np.float64]  # (p, 2m, 2m) the output forms among them, in y = [V; i]
    out_idx: NDArray[np.intp]  # which of the k forms are output forms (in the order of S)
    h: float
    levels: int
    store: MatrixStore
    balanced_norm: float  # ||D^-1 Ahat D||_1 after balancing (1/s): the Taylor pieces' scale
    scale: NDArray[np.float64]  # the balancing diagonal D (powers of two)
    W_mat: NDArray[np.float64] | None = None  # W of the state forms, contiguous (shared by a cache's regions)

    def __post_init__(self) -> None:
        p = np.array(self.pattern, dtype=int)
        self.saturated = p != 0
        self.any_saturated = bool(self.saturated.any())
        self._iu, self._w = kernels.packing(self.Ahat.shape[0])
        state_form = np.ones(len(self.W), bool)
        state_form[self.out_idx] = False
        self.mat_idx = np.flatnonzero(state_form)  # the forms of the state (not output forms)
        self.m = len(self.pattern)
        self.layout = probe_layout(self.m)
        self.small = self.Ahat.shape[0] <= _SMALL  # n + 1 <= 64 (see _SMALL)
        if self.W_mat is None:
            self.W_mat = np.ascontiguousarray(self.W[self.mat_idx])
        # contiguous pieces for the compiled kernels (see .kernels)
        self.cmdT = np.ascontiguousarray(self.probe[self.layout.command].T)  # z -> commanded voltages
        self.YT = np.ascontiguousarray(self.probe[self.layout.outputs].T)  # z -> y = [V; i]
        self._S_flat = self.S.reshape(len(self.S), 4 * self.m * self.m).T
        self._series_level = math.ceil(math.log2(max(self.balanced_norm * self.h, 1e-300)))  # theta <= 1
        # a small model's X costs less than 16 nodes a step (measured: 4 % of a 22-state run)
        self._node_theta = 1.0 if self.small else _NODE_THETA
        self._max_panels = 1 if self.small else _PANELS
        self.grams: dict[int, NDArray[np.float64]] = {}  # per level, for deferred state forms (add_gram)
        self._carry: dict[int, NDArray[np.float64]] = {}  # their compensation terms (see add_gram)
        self._adds: dict[int, int] = {}

    def phi(self, j: int) -> NDArray[np.float64]:
        """``expm(Ahat h 2^-j)``: directly every ``_DIRECT`` levels, by squaring in between
        (each squaring can double the relative error, so never more than ``_DIRECT - 1`` in a row),
        and by squaring wherever ``expm`` would itself scale and square (``||Ahat|| h 2^-j`` above
        its Pade range)."""
        key = (self.pattern, "phi", j)
        P = self.store.get(key)
        return P if P is not None else self.store.put(key, self._phi_value(j))

    def _direct(self, j: int) -> bool:
        return (self.levels - j) % _DIRECT == 0 and self.balanced_norm * self.h * 2.0**-j <= _PADE_THETA

    def _expm(self, j: int) -> NDArray[np.float64]:
        # balanced: expm picks its squarings from the norm, and ||Ahat|| is dominated by a few
        # badly scaled entries (the scaling itself is exact)
        d = self.scale
        return sla.expm(self.Ahat / d[:, None] * d[None, :] * (self.h * 2.0**-j)) * d[:, None] / d[None, :]

    def _phi_value(self, j: int) -> NDArray[np.float64]:
        """:meth:`phi` without storing what it builds (unless stored already)."""
        P = self.store.get((self.pattern, "phi", j))
        if P is not None:
            return P
        if self._direct(j):
            return self._expm(j)
        P = self._phi_value(j + 1)
        return P @ P

    def _chain(self, hi: int, lo: int):
        """``phi(k)`` for ``k = hi, hi-1, ..., lo``, the same as :meth:`phi` gives. On a large model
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
                P = self._phi_value(k)
            else:
                P = self._expm(k) if self._direct(k) else P @ P
            yield P

    def doubling(self, j: int, layers: int) -> NDArray[np.float64]:
        """``(layers, n+1, n+1)``: ``phi(j - k).T`` for ``k < layers`` (a block's doubling, for the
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

    def _group(self, group: str) -> NDArray[np.intp]:
        return self.mat_idx if group == "X" else self.out_idx

    def _packed(self, j: int, group: str = "X") -> NDArray[np.float64]:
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
            start = min(self.levels, self._series_level)
            level = next((k for k in range(j + 1, start + 1) if (self.pattern, group, k) in self.store), None)
            if level is not None:
                full = self._unpack(self.store.get((self.pattern, group, level)))
            else:
                level = max(j, start)
                full = self._finest(level, self.W[self._group(group)])
            for P in self._chain(level, j + 1):
                full = full + np.matmul(P.T, np.matmul(full, P))
            X = self.store.put(key, np.ascontiguousarray(full[:, self._iu[0], self._iu[1]]))
        return X

    def _unpack(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        n1 = self.Ahat.shape[0]
        out = np.empty((X.shape[0], n1, n1))
        out[:, self._iu[0], self._iu[1]] = X
        out[:, self._iu[1], self._iu[0]] = X
        return out

    def integral_series(self, j: int) -> tuple[float, int]:
        """The step ``tau`` of level ``j`` and the number ``K`` of terms after ``T_0`` of the
        integrals' Taylor series there (see :meth:`_finest`; also :mod:`.gram`)."""
        tau = self.h * 2.0**-j
        theta2 = 2 * self.balanced_norm * tau
        K, rest = 0, theta2 * math.exp(theta2)
        while rest > _TRUNC:
            K += 1
            rest *= theta2 / (K + 2)
        return tau, K

    def _finest(self, j: int, W: NDArray[np.float64]) -> NDArray[np.float64]:
        """Integrals over a level-``j`` step: their Taylor series at the coarsest level with
        ``theta = ||Ahat||_1 tau <= 1`` (balanced), doubled up to ``j`` (not stored).

        ``X(tau) = sum_k T_k`` with ``T_0 = tau M``, ``T_k = tau (Ahat' T_(k-1) + T_(k-1) Ahat) / (k+1)``
        (``M = L'WL``), so ``||T_k|| <= tau ||M|| (2 theta)^k / (k+1)!``: cut where the rest is below
        1e-17 of the first term."""
        top = max(j, self._series_level)
        tau, K = self.integral_series(top)
        T = tau * np.matmul(self.L.T, np.matmul(W, self.L))  # tau L' W_k L: the forms in z
        full = T
        for k in range(1, K + 1):
            TA = np.matmul(T, self.Ahat)
            T = (tau / (k + 1)) * (TA + TA.transpose(0, 2, 1))
            full = full + T
        for P in self._chain(top, j + 1):
            full = full + np.matmul(P.T, np.matmul(full, P))
        return full

    def full_kept(self, j: int) -> NDArray[np.float64]:
        """``(p, n+1, n+1)`` integral matrices of the output forms over a level-``j`` step, kept in
        the store (their per-step values in blocks of steps too long for Gauss nodes)."""
        key = (self.pattern, "Xofull", j)
        X = self.store.get(key)
        return X if X is not None else self.store.put(key, self._unpack(self._packed(j, "Xo")))

    @property
    def coarsest_node_level(self) -> int:
        """The coarsest level whose output forms still come from Gauss nodes (:meth:`uses_nodes`)."""
        return self._panel_level - int(math.log2(self._max_panels))

    @property
    def _panel_level(self) -> int:
        """The coarsest level integrated by one Gauss rule."""
        return math.ceil(math.log2(max(self.balanced_norm * self.h, 1e-300) / self._node_theta))

    def uses_nodes(self, j: int) -> bool:
        """Are the output forms of a level-``j`` step integrated from Gauss nodes?"""
        return bool(self.out_idx.size) and j >= self.coarsest_node_level

    def _node_rows(self, j: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(nodes * 2m, n+1)``: ``y = [V; i]`` at the Gauss nodes of a level-``j`` step from its
        start (from the outputs' Taylor series), and the nodes' weights (summing to 1).

        A step longer than one rule reaches is ``2^c`` equal panels, each with the rule of the
        panel level: panel ``p``'s rows are the first panel's times ``phi(j + c)^p``."""
        key = (self.pattern, "nodes", j)
        C = self.store.get(key)
        c = max(0, self._panel_level - j)
        if c:
            C1, w1 = self._node_rows(j + c)
            if C is None:
                rows, P = [C1], self.phi(j + c)
                for _ in range(2**c - 1):
                    rows.append(rows[-1] @ P)
                C = self.store.put(key, np.vstack(rows))
            return C, np.tile(w1, 2**c) / 2**c
        tau = self.h * 2.0**-j
        theta = self.balanced_norm * tau
        nodes, weights = next(rule for top, rule in _RULES if theta <= top)
        if C is None:
            K = terms_for(theta)
            T = np.empty((K + 1, 2 * self.m, self.Ahat.shape[0]))  # outputs' series: C A^k / k!
            T[0] = self.probe[self.layout.outputs]
            for k in range(K):
                T[k + 1] = (T[k] @ self.Ahat) / (k + 1)
            coef = (tau * nodes[:, None]) ** np.arange(K + 1)
            C = self.store.put(key, np.einsum("gk,kcn->gcn", coef, T).reshape(-1, T.shape[2]))
        return C, weights

    def _output_rows(self, j: int, Z: NDArray[np.float64]) -> NDArray[np.float64]:
        """Every output form's integral over a level-``j`` step from each row of ``Z``: ``(rows, p)``,
        by Gauss quadrature of ``y'Sy`` (:meth:`uses_nodes` must hold)."""
        C, weights = self._node_rows(j)
        Y = (Z @ C.T).reshape(Z.shape[0], weights.size, 2 * self.m)
        M = np.matmul((Y * weights[:, None]).transpose(0, 2, 1), Y)  # (rows, 2m, 2m): int y y'
        return (self.h * 2.0**-j) * (M.reshape(Z.shape[0], -1) @ self._S_flat)

    def add_gram(self, j: int, G: NDArray[np.float64]) -> None:
        """Add the Gram matrix ``sum z z'`` of level-``j`` steps' starts: their state forms are
        integrated at the end of the run (:func:`.gram.deferred_totals`)."""
        acc = self.grams.get(j)
        if acc is None:
            self.grams[j] = G.copy()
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

    def integrals(self, j: int, z: NDArray[np.float64], defer: bool = False) -> NDArray[np.float64]:
        """Every form's integral over a level-``j`` step from ``z`` (with ``defer``, the state
        forms' are added to the Gram matrices instead, and zero here)."""
        out = np.empty(len(self.W))
        nodes = self.uses_nodes(j)
        if (self.mat_idx.size and not defer) or (self.out_idx.size and not nodes):  # an X path
            zz = kernels.packed_outer(z)
        if self.mat_idx.size and defer:
            self.add_gram(j, np.outer(z, z))
            out[self.mat_idx] = 0.0
        elif self.mat_idx.size:
            out[self.mat_idx] = self._packed(j) @ zz
        if self.out_idx.size:
            out[self.out_idx] = self._output_rows(j, z[None])[0] if nodes else self._packed(j, "Xo") @ zz
        return out

    def output_integrals(self, j: int, Z: NDArray[np.float64]) -> NDArray[np.float64]:
        """``(rows, k)``: the output forms' integrals over a level-``j`` step from each row of ``Z``
        (the other forms' columns are zero)."""
        out = np.zeros((Z.shape[0], len(self.W)))
        if self.out_idx.size:
            if self.uses_nodes(j):
                out[:, self.out_idx] = self._output_rows(j, Z)
            else:
                out[:, self.out_idx] = np.sum(np.matmul(Z, self.full_kept(j)) * Z, axis=2).T
        return out

    def block_integrals(self, j: int, Z: NDArray[np.float64], per_row: bool = False, defer: bool = False):
        """Every form's integral summed over level-``j`` steps from the rows of ``Z``, and (if
        ``per_row``) the output forms' value on each step (:meth:`output_integrals`).

        The state forms come from the Gram matrix of the rows,
        ``sum_i z_i' X z_i = <X, sum_i z_i z_i'>`` (with ``defer``, it is added up for the end of
        the run, :meth:`add_gram`, and their totals are zero here)."""
        totals = np.empty(len(self.W))
        nodes = self.uses_nodes(j)
        if self.mat_idx.size and defer:
            self.add_gram(j, Z.T @ Z)
            totals[self.mat_idx] = 0.0
        if (self.mat_idx.size and not defer) or not nodes:
            g = kernels.gram_packed(Z)
            if self.mat_idx.size and not defer:
                totals[self.mat_idx] = self._packed(j) @ g
        rows = self.output_integrals(j, Z) if (per_row or nodes) and self.out_idx.size else None
        if self.out_idx.size:
            totals[self.out_idx] = rows[:, self.out_idx].sum(axis=0) if nodes else self._packed(j, "Xo") @ g
        return totals, rows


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
    budget : float
        Bytes the propagators and integral matrices may take (see :class:`MatrixStore`).
    outputs : dict of ndarray, optional
        Those of ``forms`` that are forms ``y'Sy`` of the motor outputs ``y = [V; i]``:
        ``S`` per name (see :func:`flexdamp.plant.output_forms`); integrated from the outputs'
        values where a step is short enough.
    """

    def __init__(self, A, B, K, V_max, forms, current, h: float, levels: int, budget: float = 2**27,
                 outputs: dict | None = None):
        self.A, self.B, self.K = A, B, K
        self.V_max = np.asarray(V_max, dtype=float)
        self.names = list(forms)
        self.W = np.array([forms[k] for k in self.names])
        m = B.shape[1]
        outputs = outputs if outputs and m else {}  # no motors, no outputs
        self.out_idx = np.array([i for i, k in enumerate(self.names) if k in outputs], dtype=np.intp)
        self.S = np.zeros((len(self.out_idx), 2 * m, 2 * m))
        for j, i in enumerate(self.out_idx):
            self.S[j] = outputs[self.names[i]]
        mat = np.setdiff1d(np.arange(len(self.names)), self.out_idx)
        self.W_mat = np.ascontiguousarray(self.W[mat])  # the state forms, shared by the regions
        self.G = current
        self.h, self.levels = h, levels
        self.n, self.m = B.shape
        self._regions: dict[tuple[int, ...], Region] = {}
        self.store = MatrixStore(budget)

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
        A2 = Ahat @ Ahat
        V, i = L[n:], self.G @ L  # z -> applied voltage, armature current
        probe = probe_layout(m).stack(command=cmd, command_rate=cmd @ Ahat, voltage=V, current=i, voltage_rate=V @ Ahat,
                                      current_rate=i @ Ahat, voltage_accel=V @ A2, current_accel=i @ A2)
        _, (scale, _) = sla.matrix_balance(Ahat, permute=False, separate=True)
        balanced = float((np.abs(Ahat) * (scale[None, :] / scale[:, None])).sum(axis=0).max())
        L = np.ascontiguousarray(L.T).T  # kept transposed: L.T is what the Taylor pieces multiply by
        return Region(pattern, Ahat, L, probe, self.W, self.S, self.out_idx, self.h, self.levels, self.store,
                      balanced, scale, self.W_mat)

    def deferred_totals(self) -> NDArray[np.float64]:
        """``(k,)``: every form's deferred integrals, summed over the regions (the state forms'
        entries; see :func:`.gram.deferred_totals`)."""
        out = np.zeros(len(self.names))
        for region in self._regions.values():
            out[region.mat_idx] += deferred_totals(region)
        return out

    @property
    def visited(self) -> list[tuple[int, ...]]:
        return list(self._regions)
