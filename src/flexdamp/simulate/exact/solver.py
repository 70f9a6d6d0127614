"""Exact piecewise-affine propagation of the saturated loop (the default integrator).

Within a saturation region the solution and every quadratic index are exact
matrix-exponential expressions (see :mod:`.regions`), so the stiff motor pole
costs nothing. The only approximation is *where* a motor enters or leaves
saturation: each step is checked at its end and along the cubic Hermite
interpolant of the commanded voltage; a failed step's interpolant says where the
switch is, the steps up to it are taken at once, and the last stretch (or the whole
failed step, where it is short enough) is one Taylor piece of the region's flow
(:mod:`.taylor`), whose command polynomial gives the first sub-step outside the
region on the finest time grid (``h 2^-levels``). The base step follows the
lightly damped modes that still move the commands (see :func:`.checks.content_step`),
coarsened as far as the content measured on exact samples after each switch allows
(:func:`.checks.measured_coarsening`: the modal bound overstates it where the
eigenbasis is ill-conditioned).
Time is kept as an integer count of the finest step; outputs fall on an exact
grid (a step across an output time is propagated exactly to it).

Once the state enters an ellipsoid ``x'Px <= c`` that lies inside the linear
region (``P`` a Lyapunov matrix of the unsaturated loop), no motor can saturate
again: the rest is linear and is stepped in vectorised blocks, or, when only the
indices are wanted, added exactly from Lyapunov equations.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy import sparse

from ...metrics import output_forms
from . import kernels
from .switch import SWITCH_TOL, content_step, descent, first_exit, measured_coarsening, region_bounds, stays
from ..loop import ClosedLoop
from .power_split import split_block, split_step
from .probe import probe_layout
from .propagators import block_states as _block_states
from .regions import Region, RegionCache
from ..result import SimulationResult
from .taylor import MAX_THETA, TaylorPiece
from ..tally import Tally

__all__ = ["run_exact"]

_BLOCK = 256
_RECHECK = 256  # accepted base steps between re-evaluations of the base step
_AFTER_SWITCH = 2  # levels below the base of the first step after a switch
_PROBE = 32  # steps of the first block after a switch, where the content is measured ...
_PROBE_MIN = 8  # ... from at least this many
_MAX_COARSEN = 5  # levels the measured content may coarsen the base step by


def _block_integrals(region: Region, level: int, start: NDArray, per_step: slice | None):
    """Integrals of every form over level-``level`` steps from each row of ``start``: the totals
    over the block ``(k,)`` and, if ``per_step`` names (output) forms, their value on each step
    ``(s, len(per_step))`` (see :meth:`.Region.block_integrals`)."""
    totals, rows = region.integrals.block(level, start, per_row=per_step is not None, defer=True)
    return totals, (rows[:, per_step] if per_step is not None else None)


def _energy_matrix(WE: NDArray):
    """``W_E`` as a sparse matrix where it is (a finite element model's mass and stiffness are
    banded: 2 % of a 206-state model's entries), else as it is."""
    return sparse.csr_array(WE) if np.count_nonzero(WE) <= 0.1 * WE.size else WE


def _energies(Z: NDArray, WE, n: int) -> NDArray:
    """Mechanical energy ``x' W_E x`` of each row of ``Z``."""
    return kernels.row_energies(Z, WE, n)


def _last_energy(Z: NDArray, WE, n: int, steps: int) -> NDArray:
    """Energies of a block's steps when only the last matters (the stop test): ``inf`` but
    at the end, so the block stops at its end at the latest."""
    E = np.full(steps, np.inf)
    E[-1] = _energies(Z[-1:], WE, n)[0]
    return E


def run_exact(
    loop: ClosedLoop,
    x0: NDArray[np.float64],
    *,
    t_max: float,
    energy_tol: float,
    t_record: float,
    out_dt: float,
    h: float | None,
    levels: int,
    power_split: bool,
    store_bytes: float = 2**27,
) -> SimulationResult:
    """Integrate from ``x0`` until the energy falls below ``energy_tol * E0`` (after
    ``t_record``), the loop provably stops saturating (indices-only runs), or ``t_max``.

    ``h`` fixes the base (switch-detection) step; by default it starts from the modes that
    move the commands from ``x0`` (:func:`content_step`) and coarsens as they decay, never
    past ``out_dt``.
    """
    plant = loop.plant
    n, m = plant.n_states, plant.n_motors
    lay = probe_layout(m)
    adaptive = h is None
    # a power-of-two number of steps per output interval lets the steps stay aligned to it
    h = h or content_step(loop, x0, out_dt)
    per_out = 1 << max(0, math.ceil(math.log2(out_dt / h - 1e-9)))
    h = out_dt / per_out
    coarsest = -int(math.log2(per_out))  # level of a step of out_dt
    # only the forms this run reports: with the power split, J_P is the sum of the motors' P_k
    keep = ["J", "J_D", "J_R"] + ([f"P{k}" for k in range(m)] if power_split else ["J_P"])
    forms = {k: loop.forms[k] for k in keep}
    outputs = {k: S for k, S in output_forms(plant).items() if k in forms}
    cache = RegionCache(plant.A, plant.B, loop.K, loop.V_max, forms, loop.current_matrix, h, levels, store_bytes,
                        outputs)
    names = cache.names
    vmax = np.asarray(loop.V_max, dtype=float)
    finite = np.isfinite(vmax)
    unit = 1 << levels  # finest time units per h

    def span(j: int) -> int:  # a level-j step in time units
        return unit >> j if j >= 0 else unit << -j

    max_units = int(math.ceil(t_max / h - 1e-9)) * unit
    rec_units = int(math.ceil(t_record / h - 1e-9)) * unit
    out_units = per_out * unit
    WE = plant.energy_matrix
    WEb = _energy_matrix(WE)  # for blocks of states

    z = np.append(np.asarray(x0, dtype=float), 1.0)
    tally = Tally(loop, x0, names, power_split=power_split)
    E0 = tally.E0
    region = cache[cache.classify(loop.command(z[:n]))]
    pr = region.probe @ z
    tally.record(0.0, z[:n], pr[lay.voltage], pr[lay.current])
    t_units = 0
    # the base level: it starts where the modal content of x0 (with any saturated input) puts it
    # and coarsens down to where that bound says it may go (``target``); after each switch (and
    # at the start) it returns to that bound and the content is measured on exact samples there,
    # the base coarsened as far as the measurement allows (see measured_coarsening)
    base = target = 0
    since_check = 0
    vtol = SWITCH_TOL * float(vmax[finite].min()) if finite.any() else 0.0

    def floor() -> int:
        """The coarsest base a measurement may give: the output grid, and no coarser than the
        motor powers' Gauss nodes reach (the current is kept exact there)."""
        return max(coarsest, region.integrals.coarsest_node_level) if region.forms.out_idx.size else coarsest

    probing = adaptive and finite.any() and floor() < base  # (without a limit nothing switches)
    longest = 0  # the coarsest base level the run took
    block = _PROBE if probing else 8
    plan: list[int | None] = []  # levels of the next steps, when closing in on a switch
    taylor_units = 0  # length of the Taylor piece ``None`` in ``plan``
    piece_from = None  # the level of a fine step taken as a Taylor piece
    level = levels  # start finely: the motors react in microseconds
    ended_by = "time_limit"
    bounds_of: dict[tuple[int, ...], tuple[NDArray, NDArray]] = {}

    def bounds_for(pattern: tuple[int, ...]) -> tuple[NDArray, NDArray]:
        if pattern not in bounds_of:
            bounds_of[pattern] = region_bounds(np.array(pattern), vmax, finite)
        return bounds_of[pattern]

    bounds = bounds_for(region.pattern)
    # the motor powers P0..P{m-1} are consecutive forms: their integral matrices are a view
    per_step = slice(names.index("P0"), names.index("P0") + m) if power_split and m else None

    def base_for(x) -> int:
        step = content_step(loop, x, out_dt)
        return min(0, max(coarsest, math.ceil(math.log2(h / step) - 1e-9)))

    def account(j: int, z0: NDArray, pr0: NDArray, pr1: NDArray) -> None:
        """Add one exact level-``j`` step from ``z0`` (probes at both ends) to the tally."""
        integrals = region.integrals.step(j, z0, defer=True)
        split = split_step(region, j, z0, pr0, pr1, integrals[per_step], per_step) if per_step else None
        tally.add_step(h * 2.0**-j, region, integrals, pr1, split)

    def piece_cap() -> float:
        """The longest Taylor piece of the current region, in finest units."""
        return MAX_THETA * unit / (region.balanced_norm * h)

    def approach(j: int, pr0: NDArray, pr1: NDArray) -> list[int | None]:
        """Plan the approach to a switch inside the failed level-``j`` step from probes ``pr0``
        to ``pr1``: its last part (or all of it) as one Taylor piece (``None``, of
        ``taylor_units``) where the region's flow is short enough for the series."""
        nonlocal taylor_units
        tau = h * 2.0**-j
        cap = piece_cap()
        if span(j) <= cap:
            taylor_units = span(j)
            return [None]
        steps = descent(bounds, pr0, pr1, lay, tau, j, base + levels)
        units, cut = 0, len(steps)
        while cut and units + span(steps[cut - 1]) <= cap:
            cut -= 1
            units += span(steps[cut])
        if cut == len(steps):
            return steps
        taylor_units = units
        return steps[:cut] + [None]

    def advance(Z: NDArray, r: int) -> NDArray:
        """Rows of ``Z`` propagated by ``r`` finest units (``r`` shorter than their step): by
        propagators for the long binary digits, by one Taylor piece for the short ones (on a
        small model only with the compiled kernels: without, the piece costs more than building
        the propagators)."""
        cap = 0.0 if region.small and not kernels.COMPILED else piece_cap()
        short = r & ((1 << int(math.log2(cap))) - 1) if cap >= 1 else 0
        for bit in range(short.bit_length(), r.bit_length()):
            if r >> bit & 1:
                Z = Z @ region.flow.phi(levels - bit).T
        if short:
            Z = np.array([TaylorPiece(region, row, short / unit * h).states(np.ones(1))[0] for row in Z])
        return Z

    def record_steps(Z: NDArray, t0_units: int, count: int, size: int) -> None:
        """Record the output times inside the ``count`` steps of ``size`` units from the rows of
        ``Z`` (``Z[0]`` at ``t0_units``): on a step end directly, else propagated to them."""
        first, last = t0_units // out_units + 1, (t0_units + count * size) // out_units
        if last < first:  # (integer arithmetic: most blocks hold no output time)
            return
        outs = out_units * np.arange(first, last + 1)
        hit = (outs - t0_units - 1) // size  # the steps (start, end] containing them
        # size divides out_units, so the output falls at the same point r of every such step
        r = size - t0_units % size
        rows = Z[hit + 1] if r == size else advance(Z[hit], r)
        PR = rows @ region.probe.T
        tally.record_many(outs / unit * h, rows[:, :n], PR[:, lay.voltage], PR[:, lay.current])

    while t_units < max_units:
        if adaptive and level == base and since_check >= _RECHECK:
            since_check = 0
            target = base_for(z[:n])
        if level == base and base > target:
            base = level = target  # coarsen: steps need not be aligned to their length
            longest = min(longest, base)
        while level is not None and span(level) > max_units - t_units:
            level += 1  # land on t_max
        if level == base:
            # step a block at once and stop at the first step that leaves the region; blocks
            # grow from 8 steps after a switch, as a region that just changed may soon change again
            blk = base
            size = span(base)
            tau = h * 2.0**-base
            steps = min(block, (max_units - t_units) // size)
            Z = _block_states(region, z, steps, base)
            PR = Z @ region.probe.T
            exit_at = first_exit(bounds, PR, lay, tau)
            # every step's energy while the 1 % time is still to be found, else the block end's
            E = _energies(Z[1:], WEb, n) if tally.t_1pct is None else _last_energy(Z, WEb, n, steps)
            tu = t_units + size * np.arange(1, steps + 1)
            t = tu / unit * h
            stop = np.nonzero((tu >= rec_units) & (E <= energy_tol * E0))[0]
            count = steps if exit_at < 0 else exit_at
            if stop.size and stop[0] < count:
                count = int(stop[0]) + 1
            if count:
                totals, steps_p = _block_integrals(region, base, Z[:count], per_step)
                split = split_block(region, base, Z, PR[: count + 1], steps_p, per_step) if per_step else None
                tally.add_block(tau, region, totals, PR[: count + 1], split)
                tally.watch_block(t[:count], E[:count])
                record_steps(Z, t_units, count, size)
                t_units += count * size
                z, pr = Z[count], PR[count]
            if probing and count >= _PROBE_MIN:
                probing = False
                base = max(floor(), base - measured_coarsening(PR[: count + 1], lay, tau, vtol, _MAX_COARSEN))
                longest = min(longest, base)
            if stop.size and stop[0] < count + (exit_at >= 0):
                ended_by = "energy_tolerance"
                break
            if exit_at >= 0:
                plan = approach(blk, PR[count], PR[count + 1])
                level = plan.pop(0)
            else:
                level = base
                block = min(2 * block, _BLOCK)
                if not region.any_saturated and loop.in_invariant_set(z[:n]):
                    ended_by = "invariant_set"
                    break
            since_check += count
            continue
        if level is not None and span(level) <= piece_cap():  # a fine step the series takes whole
            piece_from, units = level, span(level)
            level = None
        elif level is None:  # the rest of a switch's approach
            piece_from, units = None, taylor_units
        if level is None:  # one Taylor piece (see .taylor)
            piece = TaylorPiece(region, z, units / unit * h)
            r = piece.first_exit(bounds, units)
            z1 = piece.states(np.array([r / units]))[0]
            pr1 = region.probe @ z1
            integrals = piece.integrals(r / units)
            split = piece.power_split(r / units, integrals[per_step]) if per_step else None
            tally.add_step(r / unit * h, region, integrals, pr1, split)
            outs = out_units * np.arange(t_units // out_units + 1, (t_units + r) // out_units + 1)
            if outs.size:
                rows = piece.states((outs - t_units) / units)
                PRo = rows @ region.probe.T
                tally.record_many(outs / unit * h, rows[:, :n], PRo[:, lay.voltage], PRo[:, lay.current])
            t_units += r
            new = cache.classify(pr1[lay.command])
        else:
            tau = h * 2.0**-level
            z1 = region.flow.phi(level) @ z
            pr1 = region.probe @ z1
            if level < base + levels and not stays(bounds, pr, pr1, lay, tau):
                plan = approach(level, pr, pr1)
                level = plan.pop(0)
                continue
            account(level, z, pr, pr1)
            if (t_units + span(level)) // out_units != t_units // out_units:
                record_steps(np.vstack([z, z1]), t_units, 1, span(level))
            t_units += span(level)
            if level == base:
                since_check += 1
            # a checked step ends inside its region (to 1e-12 V_max): only unchecked ones can switch
            new = cache.classify(pr1[lay.command]) if level >= base + levels else region.pattern
        z = z1
        if new != region.pattern:
            region = cache[new]
            bounds = bounds_for(new)
            tally.n_switches += 1
            pr1 = region.probe @ z
            if adaptive:  # back to the modal bound's step, to measure what the switch excited
                base = max(base, target)
                probing = floor() < base
            level = min(base + _AFTER_SWITCH, base + levels)  # the check refines it if need be
            block = _PROBE if probing else 8
            plan = []
        elif plan:  # closing in on a switch
            level = plan.pop(0)
        elif level is None:  # a Taylor piece found no switch
            level = min(base + _AFTER_SWITCH, base + levels) if piece_from is None else max(piece_from - 2, base)
        else:  # grow the step, up to 4x
            level = max(level - 2, base)
        pr = pr1
        t = t_units / unit * h
        E = float(z[:n] @ WE @ z[:n])
        tally.watch_energy(t, E)
        if t_units >= rec_units and E <= energy_tol * E0:
            ended_by = "energy_tolerance"
            break
    if ended_by == "invariant_set" and (power_split or t_units < rec_units):
        # realign to the output grid (the linear phase coarsens by aligned doubling)
        gap = min((-t_units) % out_units, max_units - t_units)
        for bit in reversed(range(gap.bit_length())):
            if gap >> bit & 1:
                z1 = region.flow.phi(levels - bit) @ z
                pr1 = region.probe @ z1
                account(levels - bit, z, pr, pr1)
                t_units += 1 << bit
                z, pr = z1, pr1
        if t_units % out_units == 0:
            tally.record(t_units / unit * h, z[:n], pr[lay.voltage], pr[lay.current])
        t_units, z, ended_by = _linear_phase(
            loop, tally, region, z, t_units, unit, h, out_units, max_units, rec_units, energy_tol, per_step
        )
    t = t_units / unit * h
    if tally.last_time != t:
        pr = region.probe @ z
        tally.record(t, z[:n], pr[lay.voltage], pr[lay.current])
    tally.add_sums(cache.deferred_totals())  # the state forms of every exact step
    info = dict(regions=len(cache.visited), step=h, longest_step=h * 2.0**-longest,
                store_MB=round(cache.store.peak / 2**20, 1), rebuilt=cache.store.rebuilt)
    cache.store.clear()  # before the series are assembled
    return tally.finish(t, z[:n], ended_by, integrator="exact", **info)


def _linear_phase(loop, tally, region, z, t_units, unit, h, out_units, max_units, rec_units, energy_tol, per_step):
    """The loop can no longer saturate: step it in blocks, coarsening the step (by powers of two,
    never past the output interval) as the fast modes die out."""
    plant = loop.plant
    n, m = plant.n_states, plant.n_motors
    lay = probe_layout(m)
    WEb = _energy_matrix(plant.energy_matrix)  # for blocks of states
    E0 = tally.E0
    max_coarse = int(math.log2(out_units // unit)) + 10  # beyond the output interval only after t_record
    while t_units < max_units:
        w = loop.relevant_frequency(z[:n])
        step = math.inf if w <= 0 else 2 * math.pi / w / 16
        k = 0
        cap = max_coarse if t_units >= rec_units else max_coarse - 10
        while k < cap and h * 2 ** (k + 1) <= step and t_units % (unit << (k + 1)) == 0:
            k += 1
        size = unit << k
        steps = min(_BLOCK, (max_units - t_units) // size)
        if steps <= 0:
            break
        Z = _block_states(region, z, steps, -k)
        PR = Z @ region.probe.T
        E = _energies(Z[1:], WEb, n)
        tu = t_units + size * np.arange(1, steps + 1)
        t = tu / unit * h
        stop = np.nonzero((tu >= rec_units) & (E <= energy_tol * E0))[0]
        count = int(stop[0]) + 1 if stop.size else steps
        totals, steps_p = _block_integrals(region, -k, Z[:count], per_step)
        split = split_block(region, -k, Z, PR[: count + 1], steps_p, per_step) if per_step else None
        tally.add_block(h * 2**k, region, totals, PR[: count + 1], split)
        tally.watch_block(t[:count], E[:count])
        js = np.arange(count) if size > out_units else np.nonzero(tu[:count] % out_units == 0)[0]
        if js.size:
            tally.record_many(t[js], Z[js + 1, :n], PR[js + 1, lay.voltage], PR[js + 1, lay.current])
        t_units += count * size
        z = Z[count]
        if stop.size:
            return t_units, z, "energy_tolerance"
    return t_units, z, "time_limit"
