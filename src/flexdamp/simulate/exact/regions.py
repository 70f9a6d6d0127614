"""The saturation regions of the loop: where it is affine, and what that makes exact.

With ``V = sat(-K x)`` the loop is affine in each *region* (each motor either linear, or
saturated at ``+V_max`` / ``-V_max``). In augmented coordinates ``z = [x; 1]`` a region is
``z' = Ahat z``, so a step of length ``tau`` is exactly ``z(tau) = expm(Ahat tau) z0``
(:mod:`.propagators`) and any quadratic index over the step is exactly ``z0' X(tau) z0`` with
``X(tau) = int_0^tau expm(Ahat' t) W expm(Ahat t) dt`` (:mod:`.integrals`, :mod:`.gram`).

Steps come in dyadic levels ``h_j = h 2^-j`` (``h`` the base step, ``levels`` finer ones below
it). Propagators and integrals of every region live in one least-recently-used store under a
byte budget (:class:`.store.MatrixStore`; the deferred Gram matrices are counted in it too), so
a long run with many visited regions keeps a bounded memory (an evicted matrix is rebuilt when
needed again).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from .gram import GramSums, deferred_totals
from .integrals import Integrals
from .probe import probe_layout
from .propagators import Propagators
from .store import MatrixStore

__all__ = ["FormSet", "Region", "RegionCache", "MatrixStore"]

_SMALL = 64  # a model of fewer states is "small": its n x n matrices are cheap to build and keep


@dataclass(frozen=True, eq=False)
class FormSet:
    """The quadratic forms a run integrates (the same for all its regions).

    Attributes
    ----------
    names : list of str
        The forms, in the order of every array of integrals.
    W : ndarray ``(k, n+m, n+m)``
        Every form in ``w = [x; V]``.
    out_idx, mat_idx : ndarray of int
        Which forms are *output forms* (forms ``y'Sy`` of the motor outputs ``y = [V; i]``,
        integrated from ``y``), and which are *state forms* (from ``W``).
    S : ndarray ``(p, 2m, 2m)``
        The output forms in ``y``, in the order of ``out_idx``; ``S_flat`` is ``S`` as
        ``(4m^2, p)`` columns.
    W_mat : ndarray
        ``W[mat_idx]``, contiguous.
    """

    names: list[str]
    W: NDArray[np.float64]
    out_idx: NDArray[np.intp]
    mat_idx: NDArray[np.intp]
    S: NDArray[np.float64]
    S_flat: NDArray[np.float64]
    W_mat: NDArray[np.float64]

    @classmethod
    def build(cls, forms: dict, outputs: dict, m: int) -> FormSet:
        names = list(forms)
        W = np.array([forms[k] for k in names])
        out_idx = np.array([i for i, k in enumerate(names) if k in outputs], dtype=np.intp)
        S = np.zeros((len(out_idx), 2 * m, 2 * m))
        for j, i in enumerate(out_idx):
            S[j] = outputs[names[i]]
        mat_idx = np.setdiff1d(np.arange(len(names)), out_idx)
        return cls(names, W, out_idx, mat_idx, S, S.reshape(len(S), 4 * m * m).T, np.ascontiguousarray(W[mat_idx]))


@dataclass(eq=False)
class Region:
    """One saturation pattern: ``pattern[i]`` is 0 (linear), +1 or -1 (saturated).

    Its propagators are ``flow`` (:class:`.propagators.Propagators`), its exact integrals
    ``integrals`` (:class:`.integrals.Integrals`), the Gram matrices of its deferred state
    forms ``grams`` (:class:`.gram.GramSums`).

    Attributes
    ----------
    Ahat : ndarray ``(n+1, n+1)``
        ``z' = Ahat z`` (1/s).
    L : ndarray ``(n+m, n+1)``
        ``w = [x; V] = L z`` (kept transposed in memory: ``L.T`` is what the Taylor pieces use).
    probe : ndarray ``(8m, n+1)``
        ``z`` to the probe's blocks (:class:`.probe.ProbeLayout`, ``layout``).
    scale, balanced_norm : ndarray, float
        The balancing diagonal ``D`` (powers of two) and ``||D^-1 Ahat D||_1`` (1/s): the
        scale of the Taylor series (``theta = balanced_norm tau``).
    h, levels, store
        The run's base step (s), its number of finer levels, and its matrix store.
    saturated, any_saturated, small, series_level
        Which motors saturate; ``n + 1 <= 64``; the coarsest level with ``theta <= 1``.
    cmdT, YT : ndarray
        ``z`` to the commands and to ``y = [V; i]``, transposed and contiguous (the kernels').
    """

    pattern: tuple[int, ...]
    Ahat: NDArray[np.float64]
    L: NDArray[np.float64]
    probe: NDArray[np.float64]
    scale: NDArray[np.float64]
    balanced_norm: float
    forms: FormSet
    h: float
    levels: int
    store: MatrixStore

    def __post_init__(self) -> None:
        self.saturated = np.array(self.pattern, dtype=int) != 0
        self.any_saturated = bool(self.saturated.any())
        self.m = len(self.pattern)
        self.layout = probe_layout(self.m)
        self.small = self.Ahat.shape[0] <= _SMALL
        self.series_level = math.ceil(math.log2(max(self.balanced_norm * self.h, 1e-300)))  # theta <= 1
        self.cmdT = np.ascontiguousarray(self.probe[self.layout.command].T)
        self.YT = np.ascontiguousarray(self.probe[self.layout.outputs].T)
        self.flow = Propagators(self)
        self.grams = GramSums(self.store)
        self.integrals = Integrals(self)

    def tau(self, j: int) -> float:
        """The length of a level-``j`` step (s)."""
        return self.h * 2.0**-j


class RegionCache:
    """Builds and keeps the regions a run visits.

    Parameters
    ----------
    A, B, K : ndarray
        Plant and gain; ``V_cmd = -K x``.
    V_max : ndarray
        Limit per motor (V; ``inf`` for none).
    forms : dict of ndarray
        Quadratic forms over ``w = [x; V]`` (see :func:`flexdamp.metrics.quadratic_forms`).
    current : ndarray ``(m, n+m)``
        Armature current ``i = G w`` (A).
    h : float
        Base step (s); ``levels`` finer dyadic levels below it.
    budget : float
        Bytes the propagators and integral matrices may take (see :class:`MatrixStore`).
    outputs : dict of ndarray, optional
        Those of ``forms`` that are forms ``y'Sy`` of the motor outputs ``y = [V; i]``:
        ``S`` per name (see :func:`flexdamp.metrics.output_forms`); integrated from the outputs'
        values where a step is short enough.
    """

    def __init__(self, A, B, K, V_max, forms, current, h: float, levels: int, budget: float = 2**27,
                 outputs: dict | None = None):
        self.A, self.B, self.K = A, B, K
        self.V_max = np.asarray(V_max, dtype=float)
        m = B.shape[1]
        self.forms = FormSet.build(forms, outputs if outputs and m else {}, m)  # no motors, no outputs
        self.names = self.forms.names
        self.G = current
        self.h, self.levels = h, levels
        self.n, self.m = B.shape
        self._regions: dict[tuple[int, ...], Region] = {}
        self.store = MatrixStore(budget)

    def classify(self, u_cmd: NDArray[np.float64]) -> tuple[int, ...]:
        """The pattern of the commands ``u_cmd`` (V): 0 inside the limits, else their sign."""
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
        return Region(pattern, Ahat, L, probe, scale, balanced, self.forms, self.h, self.levels, self.store)

    def deferred_totals(self) -> NDArray[np.float64]:
        """``(k,)``: every form's deferred integrals, summed over the regions (the state forms'
        entries; see :func:`.gram.deferred_totals`)."""
        out = np.zeros(len(self.names))
        for region in self._regions.values():
            out[region.forms.mat_idx] += deferred_totals(region)
        return out

    @property
    def visited(self) -> list[tuple[int, ...]]:
        """The patterns visited so far, in order."""
        return list(self._regions)
