"""The loop forms of the exact engine's innermost routines, compiled by numba (see :mod:`.kernels`).

Each is the loop form of a NumPy routine of :mod:`.kernels` (named in its docstring) and gives
the same result up to rounding. On a small model the engine is bound by the number of NumPy
calls per switch (about 500), not by arithmetic: here one call does a routine's work. Probe
rows are laid out as :class:`.probe.ProbeLayout` says: the commands, then their rates.
"""

from __future__ import annotations

import numpy as np

__all__ = ["LOOPS", "compiled"]

LOOPS = ("poly_first_exit", "hermite_first_exit", "hermite_first_sample", "series_forms", "packed_outer",
         "block_states", "gram_packed", "row_energies", "series_coeffs", "poly_states")


def poly_first_exit(cmd, lo, hi, units, samples):
    """For :meth:`.TaylorPiece.first_exit`: first of ``units`` sub-steps at whose end the
    polynomial commands ``sum_k cmd[k] sigma^k`` leave ``[lo, hi]``, or ``units``."""
    K1, m = cmd.shape
    start, stop = 0, units
    while True:
        gap = -(-(stop - start) // samples)
        prev, found, e = start, -1, start
        while e < stop:
            e = min(e + gap, stop)
            s = e / units
            for j in range(m):
                v, p = 0.0, 1.0
                for k in range(K1):
                    v += cmd[k, j] * p
                    p *= s
                if v < lo[j] or v > hi[j]:
                    found = e
                    break
            if found >= 0:
                break
            prev = e
        if found < 0:  # first round only: a later round's last sample is the outside one
            return units
        if gap == 1:
            return found
        start, stop = prev, found


def hermite_first_exit(PR, m, tau, lo, hi):
    """For :func:`.switch.first_exit`: first step of a block whose command (the cubic Hermite
    interpolant at 1/4, 1/2, 3/4 and the end) leaves ``[lo, hi]``, or -1."""
    for s in range(PR.shape[0] - 1):
        if hermite_first_sample(PR[s], PR[s + 1], m, tau, lo, hi, 4) >= 0:
            return s
    return -1


def hermite_first_sample(pr0, pr1, m, tau, lo, hi, samples):
    """For :func:`.switch.descent` and :func:`.switch.stays`: first of ``samples`` equally spaced
    points (``1/samples .. 1``) of the cubic Hermite interpolant of the command over a step
    outside ``[lo, hi]``, or -1."""
    for k in range(samples):
        x = (k + 1) / samples
        h00, h10, h01, h11 = 2 * x**3 - 3 * x**2 + 1, x**3 - 2 * x**2 + x, -2 * x**3 + 3 * x**2, x**3 - x**2
        for j in range(m):
            v = h00 * pr0[j] + h10 * tau * pr0[m + j] + h01 * pr1[j] + h11 * tau * pr1[m + j]
            if v < lo[j] or v > hi[j]:
                return k
    return -1


def series_forms(a, CT, W, sigma, tau):
    """For :meth:`.TaylorPiece.integrals`: ``tau int_0^sigma c(s)' W_f c(s) ds`` for each form
    ``W[f]`` of ``c(s) = sum_k s^k a_k CT``."""
    c = a @ CT
    K1 = c.shape[0]
    p = np.empty(K1)
    p[0] = 1.0
    for k in range(1, K1):
        p[k] = p[k - 1] * sigma
    wts = np.empty((K1, K1))
    for k in range(K1):
        for l in range(K1):
            wts[k, l] = sigma * p[k] * p[l] / (k + l + 1)
    out = np.empty(W.shape[0])
    for f in range(W.shape[0]):
        G = (c @ W[f]) @ c.T
        out[f] = tau * np.sum(G * wts)
    return out


def triu_doubled(G):
    """The upper triangle of the symmetric ``G`` row by row (as ``numpy.triu_indices`` orders
    it), off-diagonal entries doubled: ``<X, G>`` as a packed dot product."""
    n1 = G.shape[0]
    g = np.empty(n1 * (n1 + 1) // 2)
    q = 0
    for i in range(n1):
        g[q] = G[i, i]
        q += 1
        for j in range(i + 1, n1):
            g[q] = 2.0 * G[i, j]
            q += 1
    return g


def packed_outer(z):
    """For :meth:`.Integrals.step`: ``z z'`` packed (:func:`triu_doubled`), for ``z' X z`` summed by
    BLAS as the NumPy path does."""
    return triu_doubled(np.outer(z, z))


def block_states(z, PT, steps):
    """For :func:`.propagators.block_states`: ``steps + 1`` states from ``z`` by doubling, ``PT[k]`` the
    transposed propagator of ``2^k`` steps."""
    Z = np.empty((steps + 1, z.size))
    Z[0] = z
    done, k = 1, 0
    while done <= steps:
        take = min(done, steps + 1 - done)
        Z[done : done + take] = Z[:take] @ PT[k]
        done += take
        k += 1
    return Z


def gram_packed(Z):
    """For :meth:`.Integrals.block`: the upper triangle of ``Z'Z``, off-diagonal entries
    doubled (``<X, Z'Z>`` as a packed dot product)."""
    return triu_doubled(Z.T @ Z)


def row_energies(Z, WE, n):
    """For the blocks' stop tests: ``x' W_E x`` (J) of each row's first ``n`` entries."""
    X = np.ascontiguousarray(Z[:, :n])
    Y = X @ WE
    E = np.empty(Z.shape[0])
    for r in range(Z.shape[0]):
        E[r] = np.dot(Y[r], X[r])
    return E


def series_coeffs(S, z, tau, K1, cmdT):
    """For :class:`.TaylorPiece`: the flow's coefficients ``a_k = tau^k Ahat^k z / k!`` from the kept
    ``S[k] = Ahat^k / k!`` (``k < K1``), and the commands' ``a @ cmdT``."""
    n1 = z.size
    a = (np.ascontiguousarray(S[:K1]).reshape((K1 * n1, n1)) @ z).reshape((K1, n1))
    t = 1.0
    for k in range(1, K1):
        t *= tau
        a[k] *= t
    return a, a @ cmdT


def poly_states(a, sigma):
    """For :meth:`.TaylorPiece.states`: ``sum_k sigma^k a_k`` for each ``sigma``."""
    Z = np.zeros((sigma.size, a.shape[1]))
    for r in range(sigma.size):
        p = 1.0
        for k in range(a.shape[0]):
            Z[r] += p * a[k]
            p *= sigma[r]
    return Z


def compiled(jit) -> dict:
    """Every loop of :data:`LOOPS` compiled by ``jit``, by name.

    The helpers that loops call (``triu_doubled``, ``hermite_first_sample``) are compiled first
    and replace their Python forms in this module, so the loops calling them compile against them.
    """
    names = globals()
    for helper in (triu_doubled, hermite_first_sample):
        names[helper.__name__] = jit(helper)
    return {name: names[name] if name == "hermite_first_sample" else jit(names[name]) for name in LOOPS}
