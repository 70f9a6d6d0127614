"""The exact engine's clock: time as an integer count of the finest step.

Steps come in dyadic levels: a level-``j`` step is ``h 2^-j`` long (``h`` the base step, ``j``
negative for steps longer than it), the finest ``h 2^-levels``, the *unit*. Counting time in
units keeps every step end, switch and output time exact; ``h`` divides the output interval
``out_dt`` into a power of two, so steps stay aligned to the output grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["TimeGrid", "MAX_STEP"]

#: The longest step the engine takes while a motor can saturate (s), whatever the output
#: interval: the default ``out_dt``. The drawn/returned split of the motor powers sees a sign
#: change only through a step's end values and slopes, so steps as long as a coarse output
#: interval (10 s, 100 s) missed sign changes and J_P drawn fell by 5 %, 36 % and more. With
#: steps of at most this, the indices of the study's plants agree to 1e-9 for any ``out_dt``.
MAX_STEP = 0.01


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
        The level of the longest base step: one output interval (``-log2(per_out)``), or
        :data:`MAX_STEP` when that is shorter.
    per_max : int
        Base steps in the longest step of the linear phase's reference (a power of two): those
        in ``min(out_dt, MAX_STEP)``.
    max_units, rec_units : int
        ``t_max`` in units (rounded down: a run never ends past ``t_max``) and ``t_record`` in
        units (rounded up to base steps).
    """

    h: float
    levels: int
    unit: int
    per_out: int
    out_units: int
    coarsest: int
    max_units: int
    per_max: int
    rec_units: int

    @classmethod
    def build(cls, h: float, out_dt: float, levels: int, t_max: float, t_record: float,
              max_step: float = MAX_STEP) -> TimeGrid:
        """The grid of a base step of about ``h`` (s), shortened to divide ``out_dt`` (s) in ``2^k``,
        to at most ``max_step`` and to at most ``t_max`` (so that the run can end on it)."""
        h = min(h, max_step, t_max)
        per_out = 1 << max(0, math.ceil(math.log2(out_dt / h - 1e-9)))
        h = out_dt / per_out
        unit = 1 << levels
        # base steps of blocks: one output interval at most, and never longer than max_step
        coarsest = max(-int(math.log2(per_out)), min(0, math.ceil(math.log2(h / max_step) - 1e-9)))
        return cls(h=h, levels=levels, unit=unit, per_out=per_out, out_units=per_out * unit,
                   coarsest=coarsest, max_units=max(1, int(math.floor(t_max / h * unit * (1 + 1e-12)))),
                   rec_units=int(math.ceil(t_record / h - 1e-9)) * unit, per_max=1 << -coarsest)

    def span(self, j: int) -> int:
        """A level-``j`` step in units."""
        return self.unit >> j if j >= 0 else self.unit << -j

    def seconds(self, units):
        """``units`` (an int or an array of them) in seconds."""
        return units / self.unit * self.h
