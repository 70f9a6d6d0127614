"""The exact engine's clock: time as an integer count of the finest step.

Steps come in dyadic levels: a level-``j`` step is ``h 2^-j`` long (``h`` the base step, ``j``
negative for steps longer than it), the finest ``h 2^-levels``, the *unit*. Counting time in
units keeps every step end, switch and output time exact; ``h`` divides the output interval
``out_dt`` into a power of two, so steps stay aligned to the output grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["TimeGrid"]


@dataclass(frozen=True)
class TimeGrid:
    """Units, levels and the run's limits.

    Attributes
    ----------
    h : float
        Base step (s): ``out_dt / per_out``.
    levels : int
        Dyadic levels below the base step; ``unit = 2^levels`` units make one ``h``.
    per_out : int
        Base steps per output interval (a power of two); ``out_units`` units make one.
    coarsest : int
        The level of a step of one output interval (``-log2(per_out)``).
    max_units, rec_units : int
        ``t_max`` and ``t_record`` in units (rounded up to base steps).
    """

    h: float
    levels: int
    unit: int
    per_out: int
    out_units: int
    coarsest: int
    max_units: int
    rec_units: int

    @classmethod
    def build(cls, h: float, out_dt: float, levels: int, t_max: float, t_record: float) -> TimeGrid:
        """The grid of a base step of about ``h`` (s), shortened to divide ``out_dt`` (s) in ``2^k``."""
        per_out = 1 << max(0, math.ceil(math.log2(out_dt / h - 1e-9)))
        h = out_dt / per_out
        unit = 1 << levels
        return cls(h=h, levels=levels, unit=unit, per_out=per_out, out_units=per_out * unit,
                   coarsest=-int(math.log2(per_out)), max_units=int(math.ceil(t_max / h - 1e-9)) * unit,
                   rec_units=int(math.ceil(t_record / h - 1e-9)) * unit)

    def span(self, j: int) -> int:
        """A level-``j`` step in units."""
        return self.unit >> j if j >= 0 else self.unit << -j

    def seconds(self, units):
        """``units`` (an int or an array of them) in seconds."""
        return units / self.unit * self.h
