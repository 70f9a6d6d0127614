"""The exact engine's innermost routines: numba's compiled loops where numba is installed, else NumPy.

The choice is made once, when a routine is first asked for (importing numba takes a second:
not at import): every name of :data:`NAMES` is then either the compiled loop of
:mod:`._loops` or the NumPy routine below, with the same signature and the same result up to
rounding, so callers never ask which. Without numba, or with ``NUMBA_DISABLE_JIT=1``, the
NumPy routines run. :data:`COMPILED` says which set is in use (two step-size policies of the
engine depend on what a call costs); :func:`numpy_only` swaps in the NumPy set for a while
(the tests and the benchmark compare the two).

Probe rows are laid out as :class:`.probe.ProbeLayout` says: the commands (V), then their rates (V/s).
"""

from __future__ import annotations

import importlib.util
import os
from contextlib import contextmanager
from functools import lru_cache
from types import SimpleNamespace

import numpy as np
from numpy.typing import NDArray

from .probe import probe_layout

__all__ = ["ENABLED", "NAMES", "NUMPY", "numpy_only", "packing"]

ENABLED = importlib.util.find_spec("numba") is not None and os.environ.get("NUMBA_DISABLE_JIT", "0") in ("", "0")
NAMES = ("poly_first_exit", "hermite_first_exit", "hermite_first_sample", "hermite_stays", "series_forms",
         "packed_outer", "block_states", "gram_packed", "row_energies", "series_coeffs", "poly_states")


@lru_cache(maxsize=4)
def packing(n1: int) -> tuple[tuple[NDArray, NDArray], NDArray]:
    """Upper-triangle indices of an ``n1 x n1`` matrix, and the weights (2 off the diagonal,
    where a symmetric form's terms appear twice) that make ``<X, zz'>`` a packed dot product."""
    iu = np.triu_indices(n1)
    return iu, np.where(iu[0] == iu[1], 1.0, 2.0)


def _hermite_basis_at(s: NDArray) -> NDArray:
    """Cubic Hermite basis at the points ``s``, applied to ``[g0, tau g0', g1, tau g1']``."""
    return np.stack([2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2], axis=1)


_HB = _hermite_basis_at(np.array([0.25, 0.5, 0.75]))  # interior points of a checked step
_HB4 = np.vstack([_HB, [0.0, 0.0, 1.0, 0.0]])  # and its end value


@lru_cache(maxsize=4)
def _hermite_samples(samples: int) -> NDArray:
    """The basis at ``samples`` equally spaced points ``1/samples .. 1`` of a step."""
    return _hermite_basis_at(np.arange(1, samples + 1) / samples)


def _hermite_values(pr0, pr1, m, tau) -> NDArray:
    """``(4, m)``: ``[u0, tau u0', u1, tau u1']`` from the probes at a step's ends."""
    u, du = probe_layout(m).command, probe_layout(m).command_rate
    return np.concatenate([pr0[u], tau * pr0[du], pr1[u], tau * pr1[du]]).reshape(4, m)


_DENSE = 256  # sub-steps the NumPy search evaluates all at once rather than by samples


def _poly_first_exit(cmd, lo, hi, units, samples):
    """First of ``units`` sub-steps at whose end the polynomial commands ``sum_k cmd[k] sigma^k``
    leave ``[lo, hi]`` (1-based), or ``units``: ``samples`` samples, then as many inside the first
    interval that ends outside, and so on, until an interval of at most ``_DENSE`` sub-steps is
    searched at every one (one evaluation of many points costs less than a round of few)."""
    start, stop = 0, units  # the first exit lies in (start, stop]
    while True:
        dense = stop - start <= _DENSE
        if dense:
            ends = np.arange(start + 1, stop + 1)
        else:
            gap = -(-(stop - start) // samples)
            ends = np.minimum(start + gap * np.arange(1, -(-(stop - start) // gap) + 1), stop)
        vals = np.vander(ends / units, cmd.shape[0], increasing=True) @ cmd
        bad = np.any((vals < lo) | (vals > hi), axis=1)
        if not bad.any():  # first round only: a later round's last sample is the outside one
            return units
        c = int(np.argmax(bad))
        if dense:
            return int(ends[c])
        start, stop = (int(ends[c - 1]) if c else start), int(ends[c])


def _hermite_first_exit(PR, m, tau, lo, hi):
    """First step of a block (probes ``PR`` at its step ends) whose command, the cubic Hermite
    interpolant at 1/4, 1/2, 3/4 and the end, leaves ``[lo, hi]``, or -1."""
    u, du = probe_layout(m).command, probe_layout(m).command_rate
    u0, du0, u1, du1 = PR[:-1, u], PR[:-1, du], PR[1:, u], PR[1:, du]
    interior = np.einsum("pc,csm->psm", _HB, np.array([u0, tau * du0, u1, tau * du1]))
    low = np.minimum(u1, interior.min(axis=0))  # (s, m)
    high = np.maximum(u1, interior.max(axis=0))
    bad = np.any((low < lo) | (high > hi), axis=1)
    return int(np.argmax(bad)) if bad.any() else -1


def _hermite_first_sample(pr0, pr1, m, tau, lo, hi, samples):
    """First of ``samples`` equally spaced points (``1/samples .. 1``) of the cubic Hermite
    interpolant of the command over a step outside ``[lo, hi]``, or -1."""
    vals = _hermite_samples(samples) @ _hermite_values(pr0, pr1, m, tau)
    bad = np.any((vals < lo) | (vals > hi), axis=1)
    return int(np.argmax(bad)) if bad.any() else -1


def _hermite_stays(pr0, pr1, m, tau, lo, hi):
    """Does the command stay in ``[lo, hi]`` at the step's end and at 1/4, 1/2, 3/4 of it?"""
    vals = _HB4 @ _hermite_values(pr0, pr1, m, tau)
    return bool(((vals >= lo) & (vals <= hi)).all())


@lru_cache(maxsize=8)
def _series_denominators(K1: int) -> NDArray:
    """``1 / (k + l + 1)`` for ``k, l < K1``: the integral of ``s^(k+l)`` over ``[0, 1]``."""
    k = np.arange(K1)
    return 1.0 / (k[:, None] + k[None, :] + 1)


def _series_forms(a, CT, W, sigma, tau):
    """``tau int_0^sigma c(s)' W_f c(s) ds`` for each form ``W[f]`` of ``c(s) = sum_k s^k a_k CT``.

    ``sum_kl w_kl c_k' W_f c_l = <W_f, c' w c>``: the weighted Gram matrix of the coefficients
    once, then one dot product per form (not two products with every ``W_f``)."""
    p = sigma ** np.arange(a.shape[0])
    w = (sigma * p[:, None] * p[None, :]) * _series_denominators(a.shape[0])
    c = a @ CT
    M = c.T @ (w @ c)
    return tau * (W.reshape(W.shape[0], -1) @ M.ravel())


def _packed_outer(z):
    """``z z'`` packed (:func:`packing`), for ``z' X z`` as a dot product with a packed ``X``."""
    iu, w = packing(z.size)
    return z[iu[0]] * z[iu[1]] * w


def _block_states(z, PT, steps):
    """``steps + 1`` states from ``z`` by doubling: the states ``2^k .. 2^(k+1)-1`` are the first
    ``2^k`` advanced by ``PT[k]``, the transposed propagator of ``2^k`` steps."""
    Z = np.empty((steps + 1, z.size))
    Z[0] = z
    done, k = 1, 0
    while done <= steps:
        take = min(done, steps + 1 - done)
        np.matmul(Z[:take], PT[k], out=Z[done : done + take])
        done += take
        k += 1
    return Z


def _gram_packed(Z):
    """The upper triangle of ``Z'Z``, off-diagonal entries doubled (``<X, Z'Z>`` as a packed dot product)."""
    iu, w = packing(Z.shape[1])
    return (Z.T @ Z)[iu] * w


def _row_energies(Z, WE, n):
    """``x' W_E x`` (J) of each row's first ``n`` entries (``W_E`` dense or sparse)."""
    X = Z[:, :n]
    return np.sum((WE @ X.T).T * X, axis=1)


def _series_coeffs(S, z, tau, K1, cmdT):
    """The flow's coefficients ``a_k = tau^k Ahat^k z / k!`` (``k < K1``) from the kept
    ``S[k] = Ahat^k / k!``, and the commands' ``a @ cmdT``."""
    a = S[:K1] @ z * (tau ** np.arange(K1))[:, None]
    return a, a @ cmdT


def _poly_states(a, sigma):
    """``sum_k sigma^k a_k`` for each ``sigma``."""
    return np.vander(np.asarray(sigma, dtype=float), a.shape[0], increasing=True) @ a


NUMPY = SimpleNamespace(**{name: globals()["_" + name] for name in NAMES})
"""The NumPy routines, always (a large model's block of states takes them with numba too)."""


def _compiled() -> dict:
    import numba

    from . import _loops

    loops = _loops.compiled(numba.njit(cache=True, nogil=True))
    first_sample, energies = loops["hermite_first_sample"], loops["row_energies"]

    def hermite_stays(pr0, pr1, m, tau, lo, hi):  # the end and 3 interior points: 4 samples
        return first_sample(pr0, pr1, m, tau, lo, hi, 4) < 0

    def row_energies(Z, WE, n):  # the loop takes a dense W_E, NumPy a sparse one
        return energies(Z, WE, n) if isinstance(WE, np.ndarray) else _row_energies(Z, WE, n)

    return {**loops, "hermite_stays": hermite_stays, "row_energies": row_energies}


_loaded: dict | None = None


def _load() -> None:
    global _loaded
    if _loaded is None:
        _loaded = {**(_compiled() if ENABLED else vars(NUMPY)), "COMPILED": ENABLED}
        globals().update(_loaded)


def __getattr__(name: str):
    """The routines (and ``COMPILED``), chosen and loaded on first use."""
    if name not in NAMES and name != "COMPILED":
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    _load()
    return globals()[name]


@contextmanager
def numpy_only():
    """The NumPy routines in place of the compiled ones while in the block (``COMPILED`` false)."""
    _load()
    globals().update(vars(NUMPY), COMPILED=False)
    try:
        yield
    finally:
        globals().update(_loaded)
