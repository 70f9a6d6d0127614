"""The saturated phase of an exact run: blocks of base steps, and the approach to each switch.

Steps are taken in blocks of the base level while the commands stay in their region; the
first step of a block that leaves it (:func:`.switch.first_exit`) is redone finer: the steps its
cubic Hermite interpolant says stop short of the switch (:func:`.switch.approach`), each still
checked (:func:`.switch.stays`), the last stretch one Taylor piece where the region's flow is
short enough for its series (:mod:`.taylor`), which finds the first sub-step outside the region
on the finest grid. After a switch the step starts fine again and grows 4x per accepted step.

The base level starts where the modal content of ``x0`` (with any saturated input) puts it
and coarsens down to where that bound says it may go (``target``); after each switch (and at
the start) it returns to that bound and the content is measured on exact samples there, the
base coarsened as far as the measurement allows (:func:`.switch.measured_coarsening`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from . import kernels
from .propagators import block_states
from .switch import SWITCH_TOL, approach, base_level, first_exit, measured_coarsening, region_bounds, stays
from .taylor import TaylorPiece, piece_units

__all__ = ["SaturatedPhase"]

_BLOCK = 256  # most steps of a block
_RECHECK = 256  # accepted base steps between re-evaluations of the base step
_AFTER_SWITCH = 2  # levels below the base of the first step after a switch
_PROBE = 32  # steps of the first block after a switch, where the content is measured ...
_PROBE_MIN = 8  # ... from at least this many
_MAX_COARSEN = 5  # levels the measured content may coarsen the base step by


class SaturatedPhase:
    """The saturated phase of :class:`.solver.ExactSolver`, as its methods: they read and advance
    the solver's state (``z``, ``pr``, ``t_units``, ``region``, ``level``, ``base``; see there)."""

    def _start_saturated(self, levels: int) -> None:
        """The phase's own state, at the start of a run."""
        vmax, finite = self._vmax, self._finite
        self.base = self.target = 0
        self._since_check = 0
        self._vtol = SWITCH_TOL * float(vmax[finite].min()) if finite.any() else 0.0
        self._probing = self.adaptive and finite.any() and self._floor() < self.base  # (no limit: no switch)
        self._longest = 0  # the coarsest base level the run took
        self._block = self._first_block()
        self._plan: list[int | None] = []  # levels of the next steps, when closing in on a switch
        self._taylor_units = 0  # length of the Taylor piece ``None`` in the plan
        self.level: int | None = levels  # start finely: the motors react in microseconds
        self._bounds_of: dict[tuple[int, ...], tuple[NDArray, NDArray]] = {}
        self.bounds = self._bounds_for(self.region.pattern)
        self.tally.entered(0.0, self.region.pattern)

    def _saturated_pass(self) -> str | None:
        """A block of base steps, one finer step or Taylor piece, or (a step failed its check) the
        plan of the approach to a switch. Returns why the phase ends, if it does."""
        g = self.grid
        if self.adaptive and self.level == self.base and self._since_check >= _RECHECK:
            self._since_check = 0
            self.target = base_level(self.loop, self.x, self.out_dt, g)
        if self.level == self.base and self.base > self.target:
            self.base = self.level = self.target  # coarsen: steps need not be aligned to their length
            self._longest = min(self._longest, self.base)
        while self.level is not None and g.span(self.level) > g.max_units - self.t_units:
            self.level += 1  # land on t_max
        return self._base_block() if self.level == self.base else self._single()

    def _first_block(self) -> int:
        """Steps of the first block in a region: those the content is measured on while probing;
        else 8 (a region that just changed may soon change again: the steps past an exit are
        wasted), but the longest block on a small model (there a block costs its Python
        overhead, not its states: half the blocks for the same run). The indices do not depend
        on it: the run stops at the first step below the energy tolerance (every step's energy
        is measured), and the power split does not trust a long step's interpolant unchecked
        (:func:`.power_split._doubtful`)."""
        return _PROBE if self._probing else _BLOCK if self.region.small else 8

    def _base_block(self) -> str | None:
        """Step a block at once and stop at the first step that leaves the region; blocks grow
        (:meth:`_first_block`) up to ``_BLOCK`` steps."""
        g, lay, region, base = self.grid, self.layout, self.region, self.base
        size, tau = g.span(base), g.h * 2.0**-base
        steps = min(self._block, (g.max_units - self.t_units) // size)
        Z = block_states(region, self.z, steps, base)
        PR = Z @ region.probe.T
        exit_at = first_exit(self.bounds, PR, lay, tau)
        # every step's energy: the run stops at the first step below the tolerance, whatever the
        # block's length (a stop at a block's end moved J_P_drawn by 2.6e-4 with the block length)
        E = kernels.row_energies(Z[1:], self.WEb, self.n)
        tu = self.t_units + size * np.arange(1, steps + 1)
        stop = np.nonzero((tu >= g.rec_units) & (E <= self.energy_tol * self.tally.E0))[0]
        count = steps if exit_at < 0 else exit_at
        if stop.size and stop[0] < count:
            count = int(stop[0]) + 1
        if count:
            self.records.add_block(region, base, tau, Z, PR, count)
            self.tally.watch_block(g.seconds(tu)[:count], E[:count])
            self.records.samples_in_steps(region, Z, self.t_units, count, size)
            self.t_units += count * size
            self.z, self.pr = Z[count], PR[count]
        if self._probing and count >= _PROBE_MIN:
            self._probing = False
            finer = measured_coarsening(PR[: count + 1], lay, tau, self._vtol, _MAX_COARSEN)
            self.base = max(self._floor(), base - finer)
            self._longest = min(self._longest, self.base)
        if stop.size and stop[0] < count + (exit_at >= 0):
            return "energy_tolerance"
        if exit_at >= 0:
            self._approach(base, PR[count], PR[count + 1])
        else:
            self.level = self.base
            self._block = min(2 * self._block, _BLOCK)
            if not region.any_saturated and self.loop.in_invariant_set(self.x):
                return "invariant_set"
        self._since_check += count
        return None

    def _single(self) -> str | None:
        """One step of ``level`` (checked, but for the finest levels), or one Taylor piece."""
        g, lay, region = self.grid, self.layout, self.region
        piece_from = None  # the level of a fine step taken as a Taylor piece
        if self.level is not None and g.span(self.level) <= piece_units(region, g):  # the series takes it whole
            piece_from, units = self.level, g.span(self.level)
            self.level = None
        elif self.level is None:  # the rest of a switch's approach
            units = self._taylor_units
        if self.level is None:
            z1, pr1, new = self._taylor_piece(units)
        else:
            level = self.level
            z1 = region.flow.phi(level) @ self.z
            pr1 = region.probe @ z1
            if level < self.base + g.levels and not stays(self.bounds, self.pr, pr1, lay, g.h * 2.0**-level):
                self._approach(level, self.pr, pr1)
                return None
            self.records.add_step(region, level, self.z, self.pr, pr1)
            if (self.t_units + g.span(level)) // g.out_units != self.t_units // g.out_units:
                self.records.samples_in_steps(region, np.vstack([self.z, z1]), self.t_units, 1, g.span(level))
            self.t_units += g.span(level)
            if level == self.base:
                self._since_check += 1
            # a checked step ends inside its region (to 1e-12 V_max): only unchecked ones can switch
            new = self.cache.classify(pr1[lay.command]) if level >= self.base + g.levels else region.pattern
        self.z = z1
        return self._after_step(new, pr1, piece_from)

    def _taylor_piece(self, units: int):
        """One Taylor piece of ``units``, up to its first sub-step outside the region: the state
        and probe at its end, and their pattern."""
        g, region = self.grid, self.region
        piece = TaylorPiece(region, self.z, g.seconds(units))
        r = piece.first_exit(self.bounds, units)
        z1 = piece.states(np.array([r / units]))[0]
        pr1 = region.probe @ z1
        integrals = piece.integrals(r / units)
        if self.per_step:  # split with the run's other pieces (Records.finish)
            self.records.split.add_powers(piece.powers(r / units), g.seconds(r), integrals[self.per_step])
        self.tally.add_step(g.seconds(r), region, integrals, pr1)
        outs = g.out_units * np.arange(self.t_units // g.out_units + 1, (self.t_units + r) // g.out_units + 1)
        if outs.size:
            rows = piece.states((outs - self.t_units) / units)
            self.records.samples(g.seconds(outs), rows, rows @ region.probe.T)
        self.t_units += r
        return z1, pr1, self.cache.classify(pr1[self.layout.command])

    def _after_step(self, new: tuple[int, ...], pr1: NDArray, piece_from: int | None) -> str | None:
        """After a step to ``z`` (probe ``pr1``) ending in pattern ``new``: the region and the next
        level, the energy watch and the stop test."""
        g = self.grid
        if new != self.region.pattern:
            self.region = self.cache[new]
            self.bounds = self._bounds_for(new)
            self.tally.n_switches += 1
            self.tally.entered(self.t, new)
            pr1 = self.region.probe @ self.z
            if self.adaptive:  # back to the modal bound's step, to measure what the switch excited
                self.base = max(self.base, self.target)
                self._probing = self._floor() < self.base
            self.level = min(self.base + _AFTER_SWITCH, self.base + g.levels)  # the check refines it if need be
            self._block = self._first_block()
            self._plan = []
        elif self._plan:  # closing in on a switch
            self.level = self._plan.pop(0)
        elif self.level is None:  # a Taylor piece found no switch
            self.level = min(self.base + _AFTER_SWITCH, self.base + g.levels) if piece_from is None else \
                max(piece_from - 2, self.base)
        else:  # grow the step, up to 4x
            self.level = max(self.level - 2, self.base)
        self.pr = pr1
        E = float(self.x @ self.WE @ self.x)
        self.tally.watch_energy(self.t, E)
        if self.t_units >= g.rec_units and E <= self.energy_tol * self.tally.E0:
            return "energy_tolerance"
        return None

    def _approach(self, j: int, pr0: NDArray, pr1: NDArray) -> None:
        """Plan the approach to a switch inside the failed level-``j`` step from probes ``pr0`` to
        ``pr1`` (:func:`.switch.approach`), and take its first level."""
        g = self.grid
        self._plan, self._taylor_units = approach(self.bounds, pr0, pr1, self.layout, g, j, self.base + g.levels,
                                                  piece_units(self.region, g))
        self.level = self._plan.pop(0)

    def _bounds_for(self, pattern: tuple[int, ...]) -> tuple[NDArray, NDArray]:
        if pattern not in self._bounds_of:
            self._bounds_of[pattern] = region_bounds(np.array(pattern), self._vmax, self._finite)
        return self._bounds_of[pattern]

    def _floor(self) -> int:
        """The coarsest base a measurement may give: the output grid, and no coarser than the
        motor powers' Gauss nodes reach (the current is kept exact there)."""
        coarsest, region = self.grid.coarsest, self.region
        return max(coarsest, region.integrals.coarsest_node_level) if region.forms.out_idx.size else coarsest
