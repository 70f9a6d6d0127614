"""The linear phase of an exact run: no motor can saturate any more (the state is in an invariant set).

The loop is then linear for good, and is stepped in blocks of equal steps of its (unsaturated)
region, coarsening the step by powers of two as the fast modes die out: never past 1/16 of the
period of the fastest mode still carrying amplitude, nor past the output interval before
``t_record`` (after it, up to ``2^10`` of them). First the run is realigned to the output grid
(the coarsening doubles aligned steps) by exact fine steps.
"""

from __future__ import annotations

import math

import numpy as np

from . import kernels
from .propagators import block_states

__all__ = ["LinearPhase"]

_BLOCK = 256  # most steps of a block
_BEYOND_OUTPUT = 10  # levels coarser than the output interval (or MAX_STEP) a step may take after t_record


class LinearPhase:
    """The linear phase of :class:`.solver.ExactSolver`, as its methods: they read and advance
    the solver's state (``z``, ``pr``, ``t_units``, ``region``, ``tally``; see there)."""

    def _enter_linear_phase(self) -> None:
        """Realign to the grid of ``min(out_dt, MAX_STEP)`` by exact steps of the finest levels,
        record there if it is an output time, and go on in blocks (:meth:`_linear_step`)."""
        g = self.grid
        # to the grid of min(out_dt, MAX_STEP): a realignment to a coarse output grid (100 s) took
        # steps of up to half of it, over which the power split missed the powers' sign changes
        gap = min((-self.t_units) % (g.per_max * g.unit), g.max_units - self.t_units)
        for bit in reversed(range(gap.bit_length())):
            if gap >> bit & 1:
                z1 = self.region.flow.phi(g.levels - bit) @ self.z
                pr1 = self.region.probe @ z1
                self.records.add_step(self.region, g.levels - bit, self.z, self.pr, pr1)
                self.t_units += 1 << bit
                self.z, self.pr = z1, pr1
        if self.t_units % g.out_units == 0:
            self.records.sample(g.seconds(self.t_units), self.z, self.pr)
        self.phase = "linear"
        if self.t_units >= g.max_units:
            self._end("time_limit")

    def _linear_step(self) -> None:
        """One block of equal steps, as long as the modes still moving allow."""
        g = self.grid
        # not the output interval itself: 100 s steps hid the motor powers' sign changes (J_P drawn)
        max_coarse = int(math.log2(g.per_max)) + _BEYOND_OUTPUT
        w = self.loop.relevant_frequency(self.x)
        step = math.inf if w <= 0 else 2 * math.pi / w / 16
        k = 0
        cap = max_coarse if self.t_units >= g.rec_units else max_coarse - _BEYOND_OUTPUT
        while k < cap and g.h * 2 ** (k + 1) <= step and self.t_units % (g.unit << (k + 1)) == 0:
            k += 1
        size = g.unit << k
        steps = min(_BLOCK, (g.max_units - self.t_units) // size)
        if steps <= 0:
            return self._end("time_limit")
        Z = block_states(self.region, self.z, steps, -k)
        PR = Z @ self.region.probe.T
        E = kernels.row_energies(Z[1:], self.WEb, self.n)
        tu = self.t_units + size * np.arange(1, steps + 1)
        t = g.seconds(tu)
        stop = np.nonzero((tu >= g.rec_units) & (E <= self.energy_tol * self.tally.E0))[0]
        count = int(stop[0]) + 1 if stop.size else steps
        self.records.add_block(self.region, -k, g.h * 2**k, Z, PR, count)
        self.tally.watch_block(t[:count], E[:count])
        js = np.arange(count) if size > g.out_units else np.nonzero(tu[:count] % g.out_units == 0)[0]
        if js.size:
            self.records.samples(t[js], Z[js + 1], PR[js + 1])
        self.t_units += count * size
        self.z, self.pr = Z[count], PR[count]
        if stop.size:
            self._end("energy_tolerance")
        elif self.t_units >= g.max_units:
            self._end("time_limit")
