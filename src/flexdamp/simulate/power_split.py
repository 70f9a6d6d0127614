"""Drawn and returned electrical energy of each motor over exact steps (the power split).

Where a motor's power keeps its sign over a step, the step's exact integral goes to one
side. Where it changes sign, the step is halved with exact propagators and integrals until
two successive splits agree; the last pieces are split by the power's quintic Hermite
interpolant (:func:`~.tally.positive_part`).
"""

from __future__ import annotations

import numpy as np

from .regions import Region
from .taylor import TaylorPiece
from .tally import positive_part, power_derivatives

__all__ = ["split_step", "split_block"]

_SPLIT_DEPTH = 8  # halvings of a step whose power changes sign ...
_SPLIT_RTOL = 1e-7  # ... until two successive splits agree to this fraction of its |energy| ...
_SERIES_THETA = 6.0  # ... or the step is short enough (in 1/||Ahat||_1) for its Taylor series


def split_step(region: Region, level: int, z, pr, pr1, total, m: int, p_forms: slice, depth: int = _SPLIT_DEPTH, whole=None):
    """``(drawn, returned)`` electrical energy of each motor over one level-``level`` step.

    Where the power keeps its sign the split is exact (the step's exact integral goes to
    one side). Where its interpolant changes sign (:func:`~.tally.positive_part`), the step
    is halved with exact propagators and integrals, and halved again (down to ``depth``
    levels) until the halves' split agrees with the whole's to ``_SPLIT_RTOL`` of the
    step's absolute energy (the interpolation error falls 64x per halving).
    """
    tau = region.h * 2.0**-level
    drawn, returned = whole if whole is not None else \
        positive_part(total, *power_derivatives(pr, m), *power_derivatives(pr1, m), tau)
    mixed = (drawn != 0) & (returned != 0)
    if depth == 0 or not mixed.any():
        return drawn, returned
    if region.balanced_norm * tau <= _SERIES_THETA:  # exact: the power as a polynomial
        series, _ = TaylorPiece(region, z, tau, m).power_split(1.0, total)
        drawn = np.where(mixed, series, drawn)
        return drawn, total - drawn
    zm = region.phi(level + 1) @ z
    prm = region.probe @ zm
    first = region.integrals(level + 1, z)[p_forms]
    mid = power_derivatives(prm, m)
    h1 = positive_part(first, *power_derivatives(pr, m), *mid, tau / 2)
    h2 = positive_part(total - first, *mid, *power_derivatives(pr1, m), tau / 2)
    halves = h1[0] + h2[0]
    done = ~mixed | (np.abs(halves - drawn) <= _SPLIT_RTOL * (np.abs(drawn) + np.abs(returned)))
    if not done.all():
        d1, _ = split_step(region, level + 1, z, pr, prm, first, m, p_forms, depth - 1, h1)
        d2, _ = split_step(region, level + 1, zm, prm, pr1, total - first, m, p_forms, depth - 1, h2)
        halves = np.where(done, halves, d1 + d2)
    drawn = np.where(mixed, halves, drawn)
    return drawn, total - drawn


def split_block(region: Region, level: int, Z, PR, steps_p, m: int, p_forms: slice):
    """:func:`split_step` summed over the steps of a block (rows of ``Z``, probes ``PR``)."""
    tau = region.h * 2.0**-level
    p, dp, ddp = power_derivatives(PR.T, m)
    drawn, returned = positive_part(steps_p, p[:, :-1].T, dp[:, :-1].T, ddp[:, :-1].T,
                                    p[:, 1:].T, dp[:, 1:].T, ddp[:, 1:].T, tau)
    for i in np.nonzero(((drawn != 0) & (returned != 0)).any(axis=1))[0]:
        drawn[i], returned[i] = split_step(region, level, Z[i], PR[i], PR[i + 1], steps_p[i], m, p_forms)
    return drawn.sum(axis=0), returned.sum(axis=0)
