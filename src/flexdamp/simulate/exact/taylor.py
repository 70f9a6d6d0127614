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

__all__ = ["TaylorPiece", "MAX_THETA", "terms_for", "piece_units", "positive_integral"]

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

    def power_split(self, sigma: float, totals: NDArray[np.float64]) -> tuple[NDArray, NDArray]:
        """``(drawn, returned)`` electrical energy of each motor over ``[0, sigma tau]``.

        The power ``V i`` is the product of two polynomials; its positive part is integrated
        exactly between its roots (located on a 64-point grid, refined by Newton steps), and
        ``returned`` is what is left of the exact integrals ``totals``.
        """
        probe, layout = self.region.probe, self.region.layout
        V = self.a @ probe[layout.voltage].T  # (K+1, m)
        i = self.a @ probe[layout.current].T
        drawn = np.empty(layout.m)
        for k in range(layout.m):
            drawn[k] = self.tau * positive_integral(np.convolve(V[:, k], i[:, k]), sigma)
        return drawn, totals - drawn

    def first_exit(self, bounds: tuple[NDArray, NDArray], units: int) -> int:
        """First of the ``units`` equal sub-steps at whose end the command is outside
        ``bounds`` (1-based), or ``units`` if it stays inside at every one.

        The command is sampled at ``_SAMPLES`` points, then at as many inside the first
        interval that ends outside, and so on down to single sub-steps (over a piece the
        fastest mode turns by at most ``MAX_THETA`` radians, so the samples resolve it).
        """
        return kernels.poly_first_exit(self._cmd, bounds[0], bounds[1], units, _SAMPLES)


_GRID = np.linspace(0.0, 1.0, 65)


def positive_integral(c: NDArray[np.float64], sigma: float) -> float:
    """``int_0^sigma max(p, 0)`` for the polynomial ``p(x) = sum_d c_d x^d``."""
    d = np.arange(c.size)
    x = sigma * _GRID
    vals = np.vander(x, c.size, increasing=True) @ c
    prim = np.append(0.0, c / (d + 1))  # antiderivative coefficients

    def P(t):
        return np.vander(np.atleast_1d(t), prim.size, increasing=True) @ prim

    pos = vals > 0
    if pos.all():
        return float(P(sigma)[0])
    if not pos.any():
        return 0.0
    cuts = np.nonzero(pos[:-1] != pos[1:])[0]
    dc = c[1:] * d[1:]  # derivative coefficients
    r = x[cuts] - vals[cuts] * (x[cuts + 1] - x[cuts]) / (vals[cuts + 1] - vals[cuts])  # secant
    for _ in range(4):  # Newton, kept inside the cell
        V = np.vander(r, c.size, increasing=True)
        f, df = V @ c, V[:, :-1] @ dc
        step = np.divide(f, df, out=np.zeros_like(f), where=df != 0)
        r = np.clip(r - step, x[cuts], x[cuts + 1])
    # the sign is constant between consecutive points of [0, roots..., sigma]
    edges = np.concatenate([[0.0], r, [sigma]])
    inside = np.concatenate([[pos[0]], ~pos[cuts]])  # the sign just after each left edge
    Pe = P(edges)
    return float(np.sum((Pe[1:] - Pe[:-1])[np.asarray(inside, bool)]))
