"""The last stretch before a switch, by the Taylor series of the region's flow.

Over a stretch ``[0, tau]`` where ``theta = ||Ahat||_1 tau`` is small (the norm of the
balanced matrix, :func:`scipy.linalg.matrix_balance`: its power-of-two scaling commutes
with rounding, so the series is computed in the original coordinates), the flow
``z(s) = expm(Ahat s) z0`` is its Taylor polynomial to rounding:
``z(sigma tau) = sum_k sigma^k a_k`` with ``a_k = (tau Ahat)^k z0 / k!``, truncated where
the remainder bound ``theta^(K+1)/(K+1)! e^theta`` falls below ``1e-17``. The commanded
voltage is then a polynomial in ``sigma``: where it first leaves its region is found on the
finest time grid without a propagator for every level, and the state there and every
quadratic index up to there follow from the same coefficients,
``int_0^(sigma tau) w'Ww ds = tau sum_kl sigma^(k+l+1)/(k+l+1) (L a_k)' W (L a_l)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from . import kernels
from .integrals import terms_for
from .regions import Region

__all__ = ["TaylorPiece", "MAX_THETA", "terms_for", "piece_units", "positive_integral", "positive_integrals",
           "row_powers"]

MAX_THETA = 1.0  # longest stretch, in units of 1/||Ahat||_1 (about 19 terms)
_SAMPLES = 32  # samples of the command per round of the search for its first exit
_K_MAX = terms_for(MAX_THETA)


def piece_units(region: Region, grid) -> float:
    """The longest Taylor piece of ``region``, ``MAX_THETA / ||Ahat||_1``, in units of ``grid``
    (a :class:`.grid.TimeGrid`)."""
    return MAX_THETA * grid.unit / (region.balanced_norm * grid.h)


class TaylorPiece:
    """The flow of ``region`` from ``z`` over ``[0, tau]`` as a polynomial in ``sigma = s / tau``."""

    def __init__(self, region: Region, z: NDArray[np.float64], tau: float):
        K = terms_for(region.balanced_norm * tau)
        kept = region.small and K <= _K_MAX  # one product with the region's kept A^k / k!, not K of them
        if kept:
            a, cmd = kernels.series_coeffs(region.flow.series(_K_MAX), z, tau, K + 1, region.cmdT)
        else:
            At = region.Ahat * tau
            a = np.empty((K + 1, z.size))
            a[0] = z
            for k in range(K):
                a[k + 1] = (At @ a[k]) / (k + 1)
            cmd = a @ region.cmdT
        self.region, self.tau, self.a = region, tau, a
        self._cmd = cmd  # (K+1, m) coefficients of the commands

    def states(self, sigma: NDArray) -> NDArray[np.float64]:
        """``z(sigma tau)`` for each ``sigma``, shape ``(len(sigma), n+1)``."""
        return kernels.poly_states(self.a, np.asarray(sigma, dtype=float))

    def integrals(self, sigma: float) -> NDArray[np.float64]:
        """Every form's integral over ``[0, sigma tau]`` (the output forms from the coefficients of
        ``y = [V; i]``, which keep the current's small difference of large terms)."""
        r = self.region
        f = r.forms
        out = np.empty(len(f.W))
        for idx, CT, W in ((f.mat_idx, r.L.T, f.W_mat), (f.out_idx, r.YT, f.S)):
            if idx.size:
                out[idx] = kernels.series_forms(self.a, CT, W, sigma, self.tau)
        return out

    def powers(self, sigma: float = 1.0) -> NDArray[np.float64]:
        """``(m, 2K+1)``: each motor's power ``V i`` (W) at ``u sigma tau`` as a polynomial in ``u``; its
        positive part over ``[0, 1]`` (:func:`positive_integrals`) times ``sigma tau`` is the energy drawn
        over ``[0, sigma tau]`` (:class:`.power_split.PowerSplit` splits the run's pieces so, together)."""
        probe, layout = self.region.probe, self.region.layout
        V = self.a @ probe[layout.voltage].T  # (K+1, m)
        i = self.a @ probe[layout.current].T
        power = np.array([np.convolve(V[:, k], i[:, k]) for k in range(layout.m)])
        return power if sigma == 1.0 else power * sigma ** np.arange(power.shape[1])

    def first_exit(self, bounds: tuple[NDArray, NDArray], units: int) -> int:
        """First of the ``units`` equal sub-steps at whose end the command is outside
        ``bounds`` (1-based), or ``units`` if it stays inside at every one.

        The command is sampled at ``_SAMPLES`` points, then at as many inside the first
        interval that ends outside, and so on down to single sub-steps (over a piece the
        fastest mode turns by at most ``MAX_THETA`` radians, so the samples resolve it).
        """
        return kernels.poly_first_exit(self._cmd, bounds[0], bounds[1], units, _SAMPLES)


def row_powers(region: Region, Z: NDArray[np.float64], tau: float) -> NDArray[np.float64]:
    """``(rows, m, 2K+1)``: :meth:`TaylorPiece.powers` of a piece of ``tau`` s from each row of
    ``Z``, all rows at once (the same series; the split's short steps come by the hundred).

    Only the voltage and current of each coefficient are needed, so the series is carried by
    those ``2m`` rows of the probe (``probe (tau Ahat)^k / k!``, once per call) and each row of ``Z``
    takes one product with them: ``2m/n`` of the arithmetic and memory of forming every ``a_k``."""
    K = terms_for(region.balanced_norm * tau)
    probe, layout = region.probe, region.layout
    m = layout.m
    rows = np.vstack([probe[layout.voltage], probe[layout.current]])  # (2m, n)
    if region.small and K <= _K_MAX:  # the kept A^k / k!, as TaylorPiece takes them
        P = rows @ region.flow.series(_K_MAX)[: K + 1]  # (K+1, 2m, n)
        P *= (tau ** np.arange(K + 1))[:, None, None]
    else:
        At = region.Ahat * tau
        P = np.empty((K + 1,) + rows.shape)
        P[0] = rows
        for k in range(K):
            P[k + 1] = (P[k] @ At) / (k + 1)
    # coefficient-major, (K+1, 2m, rows): each term of the product below is one contiguous pass (12x
    # faster than row-major for thousands of rows)
    Y = (P.reshape(-1, P.shape[2]) @ Z.T).reshape(K + 1, 2 * m, len(Z))
    V, i = Y[:, :m], Y[:, m:]
    power = np.zeros((2 * K + 1, m, len(Z)))
    for k in range(K + 1):  # the product of the two polynomials
        power[k: k + K + 1] += V[k] * i
    return power.transpose(2, 1, 0)


_GRID = np.linspace(0.0, 1.0, 65)


def positive_integral(c: NDArray[np.float64], sigma: float) -> float:
    """``int_0^sigma max(p, 0)`` for the polynomial ``p(x) = sum_d c_d x^d``."""
    return float(positive_integrals(np.asarray(c, dtype=float)[None], sigma)[0])


def positive_integrals(C: NDArray[np.float64], sigma: float) -> NDArray[np.float64]:
    """``int_0^sigma max(p_j, 0)`` for each row's polynomial ``p_j(x) = sum_d C[j, d] x^d``.

    The roots are located on a 64-cell grid and refined by Newton steps (kept inside their
    cell); the positive part is then the antiderivative ``P`` summed over the roots where
    ``p`` turns negative, less over those where it turns positive, plus ``P(sigma)`` where
    it ends positive (``P(0) = 0``). All rows at once: one pass, not one per polynomial.
    """
    J, D = C.shape
    d = np.arange(D)
    x = sigma * _GRID
    vals = np.vander(x, D, increasing=True) @ C.T  # (65, J)
    prim = C / (d + 1)  # antiderivative coefficients of x^(d+1)
    pos = vals > 0
    out = np.where(pos[-1], (prim * sigma ** (d + 1)).sum(axis=1), 0.0)  # P(sigma) where p ends positive
    cell, col = np.nonzero(pos[:-1] != pos[1:])
    if cell.size:
        c = C[col]  # (k, D)
        dc = c[:, 1:] * d[1:]  # derivative coefficients
        v0, v1 = vals[cell, col], vals[cell + 1, col]
        lo, hi = x[cell], x[cell + 1]
        r = lo - v0 * (hi - lo) / (v1 - v0)  # secant
        for _ in range(4):  # Newton, kept inside the cell
            pw = np.vander(r, D, increasing=True)  # r^d by products (pow is 20x slower)
            f, df = (pw * c).sum(axis=1), (pw[:, :-1] * dc).sum(axis=1)
            step = np.divide(f, df, out=np.zeros_like(f), where=df != 0)
            r = np.clip(r - step, lo, hi)
        Pr = (prim[col] * (np.vander(r, D, increasing=True) * r[:, None])).sum(axis=1)
        np.add.at(out, col, np.where(pos[cell, col], Pr, -Pr))  # + -> - ends a positive stretch
    return out
