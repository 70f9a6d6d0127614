"""Drawn and returned electrical energy of each motor over exact steps (the power split).

Where a motor's power keeps its sign over a step, the step's exact integral goes to one
side. Where it changes sign, a step short enough for the region's Taylor series is split
exactly by it (the power as a polynomial, :meth:`.taylor.TaylorPiece.power_split`); a longer
one is halved with exact propagators and integrals until two successive splits agree or
the halves are that short, the last pieces split by the power's quintic Hermite
interpolant (:func:`~.tally.positive_part`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .regions import Region
from .taylor import TaylorPiece
from ..tally import positive_part, power_derivatives

__all__ = ["split_step", "split_block"]

_SPLIT_DEPTH = 8  # halvings of a step whose power changes sign ...
_SPLIT_RTOL = 1e-7  # ... until two successive splits agree to this fraction of its |energy| ...
_SERIES_THETA = 6.0  # ... or the step is short enough (in 1/||Ahat||_1) for its Taylor series


def split_step(region: Region, level: int, z, pr, pr1, total, p_forms: slice):
    """``(drawn, returned)`` electrical energy of each motor over one level-``level`` step
    from ``z`` (probes ``pr``, ``pr1`` at its ends, exact integrals ``total`` of the motor powers)."""
    drawn = _split_rows(region, level, z[None], pr[None], pr1[None], np.asarray(total)[None], p_forms)[0]
    return drawn, total - drawn


def split_block(region: Region, level: int, Z, PR, steps_p, p_forms: slice):
    """:func:`split_step` summed over the steps of a block (rows of ``Z``, probes ``PR``)."""
    drawn = _split_rows(region, level, Z[: len(steps_p)], PR[:-1], PR[1:], steps_p, p_forms)
    return drawn.sum(axis=0), (steps_p - drawn).sum(axis=0)


def _split_rows(region: Region, level: int, Z, PR0, PR1, total, p_forms: slice, depth: int = _SPLIT_DEPTH,
                whole=None):
    """Drawn energy ``(rows, m)`` of level-``level`` steps from the rows of ``Z``.

    Where the power keeps its sign the split is exact (the step's exact integral goes to
    one side). Where its interpolant changes sign (:func:`~.tally.positive_part`), a step
    short enough for the region's Taylor series is split by it exactly; a longer one is
    halved with exact propagators and integrals, and halved again (down to ``depth``
    levels) until the halves' split agrees with the whole's to ``_SPLIT_RTOL`` of the
    step's absolute energy (the interpolation error falls 64x per halving). All steps of
    one level are halved together: one pass per level, not per step.
    """
    tau = region.h * 2.0**-level
    layout = region.layout
    drawn, returned = whole if whole is not None else \
        positive_part(total, *power_derivatives(PR0, layout), *power_derivatives(PR1, layout), tau)
    mixed = (drawn != 0) & (returned != 0)
    rows = np.nonzero(mixed.any(axis=1))[0]
    if depth == 0 or not rows.size:
        return drawn
    out = drawn.copy()
    if region.balanced_norm * tau <= _SERIES_THETA:  # exact: the power as a polynomial
        for i in rows:
            series, _ = TaylorPiece(region, Z[i], tau).power_split(1.0, total[i])
            out[i] = np.where(mixed[i], series, drawn[i])
        return out
    z, pr0, pr1, tot, mix = Z[rows], PR0[rows], PR1[rows], total[rows], mixed[rows]
    zm = z @ region.flow.phi(level + 1).T
    prm = zm @ region.probe.T
    first = region.integrals.outputs(level + 1, z)[:, p_forms]
    mid = power_derivatives(prm, layout)
    h1 = positive_part(first, *power_derivatives(pr0, layout), *mid, tau / 2)
    h2 = positive_part(tot - first, *mid, *power_derivatives(pr1, layout), tau / 2)
    halves = h1[0] + h2[0]
    d, r = drawn[rows], returned[rows]
    done = ~mix | (np.abs(halves - d) <= _SPLIT_RTOL * (np.abs(d) + np.abs(r)))
    need = np.nonzero(~done.all(axis=1))[0]
    if need.size:  # both halves of every unfinished step, in one pass
        k = need.size
        sub = _split_rows(region, level + 1, np.vstack([z[need], zm[need]]), np.vstack([pr0[need], prm[need]]),
                          np.vstack([prm[need], pr1[need]]), np.vstack([first[need], (tot - first)[need]]),
                          p_forms, depth - 1, (np.vstack([h1[0][need], h2[0][need]]), np.vstack([h1[1][need], h2[1][need]])))
        halves[need] = np.where(done[need], halves[need], sub[:k] + sub[k:])
    out[rows] = np.where(mix, halves, d)
    return out
