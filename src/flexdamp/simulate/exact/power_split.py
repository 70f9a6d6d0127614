"""Drawn and returned electrical energy of each motor over exact steps (the power split).

Where a motor's power keeps its sign over a step, the step's exact integral goes to one
side. Where it changes sign, a step short enough for the region's Taylor series is split
exactly by it (the power as a polynomial, :meth:`.taylor.TaylorPiece.powers`); a longer
one is halved with exact propagators and integrals until two successive splits agree or
the halves are that short, the last pieces split by the power's quintic Hermite
interpolant (:func:`~.tally.positive_part`).
"""

from __future__ import annotations

import numpy as np

from .regions import Region
from .taylor import positive_integrals, row_powers
from ..tally import positive_part, power_derivatives, quintic_midpoint

__all__ = ["PowerSplit"]

_SPLIT_DEPTH = 8  # halvings of a step whose power changes sign ...
_SPLIT_RTOL = 1e-7  # ... until two successive splits agree to this fraction of its |energy| ...
_SERIES_THETA = 6.0  # ... or the step is short enough (in 1/||Ahat||_1) for its Taylor series
_DOUBT = 1e-3  # a longer step's interpolant is trusted where it errs by less than this at the midpoint
_PENDING = 2**21  # most numbers kept (16 MiB: the steps of all regions and levels) before they are split
_CHUNK = 4096  # most steps split in one pass: each halving doubles the steps still mixed, so without a
# bound a run whose power changes sign within every step (fast modes excited) grows them 2^8-fold


def _series_fits(region: Region, tau: float) -> bool:
    """Is a step of ``tau`` s of ``region`` short enough to split exactly by its Taylor series?"""
    return region.balanced_norm * tau <= _SERIES_THETA


def _split_rows(region: Region, level: int, Z, PR0, PR1, total, p_forms: slice, depth: int = _SPLIT_DEPTH,
                whole=None, doubt=None):
    """Drawn energy ``(rows, m)`` of level-``level`` steps from the rows of ``Z``.

    Where the power keeps its sign the split is exact (the step's exact integral goes to
    one side). Where its interpolant changes sign (:func:`~.tally.positive_part`), a step
    short enough for the region's Taylor series is split by it exactly; a longer one is
    halved with exact propagators and integrals, and halved again (down to ``depth``
    levels) until the halves' split agrees with the whole's to ``_SPLIT_RTOL`` of the
    step's absolute energy (the interpolation error falls 64x per halving). All steps of
    one level are halved together: one pass per level, not per step. ``doubt`` ``(rows, m)``
    marks where the interpolant's sign is not trusted (:func:`_doubtful`): split as if it changed.
    """
    if len(Z) > _CHUNK:  # the rows are independent: split them a chunk at a time, memory bounded
        cut = range(0, len(Z), _CHUNK)
        return np.concatenate([
            _split_rows(region, level, Z[a:a + _CHUNK], PR0[a:a + _CHUNK], PR1[a:a + _CHUNK], total[a:a + _CHUNK],
                        p_forms, depth, None if whole is None else (whole[0][a:a + _CHUNK], whole[1][a:a + _CHUNK]),
                        None if doubt is None else doubt[a:a + _CHUNK]) for a in cut])
    tau = region.h * 2.0**-level
    layout = region.layout
    drawn, returned = whole if whole is not None else \
        positive_part(total, *power_derivatives(PR0, layout), *power_derivatives(PR1, layout), tau)
    mixed = (drawn != 0) & (returned != 0)
    if doubt is not None:
        mixed |= doubt
    rows = np.nonzero(mixed.any(axis=1))[0]
    if depth == 0 or not rows.size:
        return drawn
    out = drawn.copy()
    if _series_fits(region, tau):  # exact: the power as a polynomial
        series = tau * positive_integrals(row_powers(region, Z[rows], tau).reshape(rows.size * layout.m, -1), 1.0)
        out[rows] = np.where(mixed[rows], series.reshape(rows.size, layout.m), drawn[rows])
        return out
    z, pr0, pr1, tot, mix = Z[rows], PR0[rows], PR1[rows], total[rows], mixed[rows]
    zm = z @ region.flow.phi(level + 1).T
    prm = zm @ region.probe.T
    first = region.integrals.outputs(level + 1, z)[:, p_forms]
    mid = power_derivatives(prm, layout)
    h1 = positive_part(first, *power_derivatives(pr0, layout), *mid, tau / 2)
    h2 = positive_part(tot - first, *mid, *power_derivatives(pr1, layout), tau / 2)
    doubted = None if doubt is None else doubt[rows]

    def again(need, whole):
        Zh, P0, P1 = np.vstack([z[need], zm[need]]), np.vstack([pr0[need], prm[need]]), np.vstack([prm[need], pr1[need]])
        sub = None
        if doubted is not None:  # a doubted step's halves: doubted again where their own interpolant is not trusted
            sub = np.vstack([doubted[need], doubted[need]])
            if not _series_fits(region, tau / 2):
                sub &= _doubtful(region, level + 1, Zh, power_derivatives(P0, layout), power_derivatives(P1, layout))
        return _split_rows(region, level + 1, Zh, P0, P1, np.vstack([first[need], (tot - first)[need]]), p_forms,
                           depth - 1, whole, sub)
    out[rows] = refine_halves(drawn[rows], returned[rows], mix, h1, h2, again, force=doubted)
    return out


def refine_halves(drawn, returned, mixed, h1, h2, split_again, force=None):
    """The halving rule of a power split, for the exact engine's steps and the sampled holds' cells alike.

    ``drawn``, ``returned``: the whole cells' split ``(cells, m)``; ``mixed``: where both are nonzero;
    ``h1``, ``h2``: ``(drawn, returned)`` of each half. A cell is settled when the halves' drawn
    energy agrees with the whole's to ``_SPLIT_RTOL`` of its absolute energy; the cells not settled
    are split again together, ``split_again(need, whole)`` returning the drawn energy of both halves
    of the rows ``need`` stacked ``(2 k, m)`` (``whole``: their halves' own split). ``force`` marks cells
    split again whatever the agreement (an interpolant not trusted: the halves' may agree with it and
    both miss the same sign changes). Returns the drawn energy of every cell.
    """
    halves = h1[0] + h2[0]
    done = ~mixed | (np.abs(halves - drawn) <= _SPLIT_RTOL * (np.abs(drawn) + np.abs(returned)))
    if force is not None:
        done &= ~force
    need = np.nonzero(~done.all(axis=1))[0]
    if need.size:  # both halves of every unsettled cell, in one pass
        k = need.size
        sub = split_again(need, (np.vstack([h1[0][need], h2[0][need]]), np.vstack([h1[1][need], h2[1][need]])))
        halves[need] = np.where(done[need], halves[need], sub[:k] + sub[k:])
    return np.where(mixed, halves, drawn)


class PowerSplit:
    """A run's drawn and returned energy of each motor, over its exact steps.

    Steps are kept per region and level, up to ``_PENDING`` numbers at a time, and screened together:
    those whose power keeps its sign (by the quintic interpolant's screen) go to one side at
    once; the others, thousands per run where the power changes sign at the fastest mode's
    frequency, are split together (:func:`_split_rows`, row by row the same arithmetic as
    one at a time: batching changes only the order of the sums).
    """

    def __init__(self, m: int, p_forms: slice):
        self.p_forms = p_forms
        self.drawn, self.returned = np.zeros(m), np.zeros(m)
        self._pending: dict[tuple, tuple[Region, list]] = {}
        self._polys: dict[int, list] = {}  # Taylor pieces' powers, by polynomial length
        self._count = 0

    def add(self, region: Region, level: int, Z, PR, total) -> None:
        """Consecutive steps of ``level`` from the rows of ``Z`` (probes ``PR`` at their ends, one
        row more than ``Z``; exact integrals ``total`` ``(rows, m)`` of the motor powers). Kept
        with the region's other steps of the level and screened together (:meth:`flush`): a
        block or single step screened alone cost more in calls than in arithmetic."""
        _, parts = self._pending.setdefault((region.pattern, level), (region, []))
        parts.append((Z, PR[:-1], PR[1:], total))
        self._count += Z.size + 2 * PR.size + total.size
        if self._count >= _PENDING:
            self.flush()

    def add_powers(self, powers, span: float, total) -> None:
        """A Taylor piece of ``span`` s: ``powers`` ``(m, D)``, each motor's power as a polynomial
        over ``[0, 1]`` (:meth:`.taylor.TaylorPiece.powers`), and its exact integrals ``total``."""
        self._polys.setdefault(powers.shape[1], []).append((powers, span, total))
        self._count += powers.size + total.size
        if self._count >= _PENDING:
            self.flush()

    def flush(self) -> None:
        """Split every kept step and Taylor piece."""
        for pieces in self._polys.values():
            C = np.concatenate([c for c, _, _ in pieces])
            span = np.repeat([s for _, s, _ in pieces], len(pieces[0][0]))
            drawn = (span * positive_integrals(C, 1.0)).reshape(len(pieces), -1)
            total = np.array([t for _, _, t in pieces])
            self.drawn += drawn.sum(axis=0)
            self.returned += (total - drawn).sum(axis=0)
        self._polys.clear()
        for (_, level), (region, parts) in self._pending.items():
            Z, PR0, PR1, total = (np.concatenate(a) for a in zip(*parts))
            self._screened(region, level, Z, PR0, PR1, total)
        self._pending.clear()
        self._count = 0

    def _screened(self, region: Region, level: int, Z, PR0, PR1, total) -> None:
        """Every step split by its power's quintic interpolant at once (one where it keeps its sign
        goes to one side), those it splits or cannot be trusted on (:func:`_doubtful`) refined
        (:func:`_split_rows`, given the split)."""
        tau = region.h * 2.0**-level
        d0, d1 = power_derivatives(PR0, region.layout), power_derivatives(PR1, region.layout)
        drawn, returned = positive_part(total, *d0, *d1, tau)
        mixed = (drawn != 0) & (returned != 0)
        doubt = None if _series_fits(region, tau) else _doubtful(region, level, Z, d0, d1)
        rows = np.nonzero((mixed if doubt is None else mixed | doubt).any(axis=1))[0]
        if rows.size:
            drawn[rows] = _split_rows(region, level, Z[rows], PR0[rows], PR1[rows], total[rows], self.p_forms,
                                      whole=(drawn[rows], returned[rows]),
                                      doubt=None if doubt is None else doubt[rows])
        self.drawn += drawn.sum(axis=0)
        self.returned += (total - drawn).sum(axis=0)


def _doubtful(region: Region, level: int, Z, d0, d1):
    """``(rows, m)``: where a long step's quintic interpolant of the power (from its ends) misses
    the exact power at the step's midpoint by more than ``_DOUBT`` of the power's size there
    (the interpolant then does not resolve the power, and its sign over the step is not trusted:
    steps of the linear phase that it said kept their sign changed it, and J_P_drawn moved
    by up to 5e-3 with the step size)."""
    tau = region.h * 2.0**-level
    pm = power_derivatives(Z @ region.flow.phi(level + 1).T @ region.probe.T, region.layout)[0]
    mid = quintic_midpoint(*d0, *d1, tau)
    scale = np.abs(d0[0]) + np.abs(d1[0]) + np.abs(pm)
    return np.abs(mid - pm) > _DOUBT * scale
