"""Exact piecewise-affine propagation of the saturated loop (the default integrator).

Within a saturation region the solution and every quadratic index are exact
matrix-exponential expressions (see :mod:`.regions`), so the stiff motor pole
costs nothing. The only approximation is *where* a motor enters or leaves
saturation: steps are halved (down to ``h 2^-levels``) until each accepted step
stays inside one region, checked at its end and along the cubic Hermite
interpolant of the commanded voltage. Time is kept as an integer count of the
finest step, so steps stay aligned and outputs fall on an exact grid.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .loop import ClosedLoop
from .regions import Region, RegionCache
from .result import SimulationResult
from .tally import Tally

__all__ = ["run_exact"]

_S = np.array([0.25, 0.5, 0.75])
# Hermite basis at the interior probe points: value = a g0 + b h d0 + c g1 + e h d1
_H00 = 2 * _S**3 - 3 * _S**2 + 1
_H10 = _S**3 - 2 * _S**2 + _S
_H01 = -2 * _S**3 + 3 * _S**2
_H11 = _S**3 - _S**2


def _inside(pattern: NDArray, vmax: NDArray, u0, du0, u1, du1, tau: float, tol: float) -> bool:
    """Does the commanded voltage stay in the region's range over the step?"""
    interior = np.outer(_H00, u0) + tau * np.outer(_H10, du0) + np.outer(_H01, u1) + tau * np.outer(_H11, du1)
    vals = np.vstack([u1[None, :], interior])
    lin = pattern == 0
    slack = vmax * tol
    if np.any(lin & np.any(np.abs(vals) > vmax + slack, axis=0)):
        return False
    sat = ~lin
    return not np.any(sat & np.any(pattern * vals < vmax - slack, axis=0))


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
) -> SimulationResult:
    """Integrate from ``x0`` until the energy falls below ``energy_tol * E0`` (after
    ``t_record``), the loop provably stops saturating (when ``power_split`` is off and
    nothing needs recording), or ``t_max``."""
    plant = loop.plant
    n, m = plant.n_states, plant.n_motors
    if h is None:
        # resolve the fastest closed-loop oscillation: ~16 steps per period
        h = min(out_dt, 2 * math.pi / max(loop.fastest_oscillation, 1e-9) / 16)
    per_out = max(1, math.ceil(out_dt / h - 1e-9))
    h = out_dt / per_out
    cache = RegionCache(plant.A, plant.B, loop.K, loop.V_max, loop.forms, loop.current_matrix, h, levels)
    names = cache.names
    p_idx = [names.index(f"P{k}") for k in range(m)]
    vmax = np.where(np.isfinite(loop.V_max), loop.V_max, np.inf)
    unit = 1 << levels  # finest steps per h
    out_units = per_out * unit
    max_units = int(math.ceil(t_max / h)) * unit
    rec_units = int(math.ceil(t_record / h)) * unit

    z = np.append(np.asarray(x0, dtype=float), 1.0)
    tally = Tally(loop, x0, names, power_split=power_split)
    region = cache[cache.classify(loop.command(z[:n]))]
    probe = region.probe @ z
    tally.record(0.0, z[:n], probe[2 * m : 3 * m], probe[3 * m : 4 * m])
    t_units = 0
    level = levels  # start finely: the motors react in microseconds
    E0 = tally.E0
    ended_by = "time_limit"
    guard = 0
    while t_units < max_units:
        guard += 1
        if guard > 50_000_000:
            raise RuntimeError("exact integrator: step limit reached (chattering?)")
        size = unit >> level
        phi = region.phi(level)
        z1 = phi @ z
        probe1 = region.probe @ z1
        tau = h * 2.0**-level
        ok = _inside(
            np.array(region.pattern), vmax, probe[:m], probe[m : 2 * m], probe1[:m], probe1[m : 2 * m], tau, 1e-12
        )
        if not ok and level < levels:
            level += 1
            continue
        # accept the step
        X = region.X(level)
        integrals = (X @ z).reshape(len(names), -1) @ z
        tally.add_step(tau, region.pattern, integrals, p_idx, probe, probe1, m)
        t_units += size
        z = z1
        new_pattern = cache.classify(probe1[:m])
        if new_pattern != region.pattern:
            region = cache[new_pattern]
            tally.n_switches += 1
            probe1 = region.probe @ z
            level = levels
        else:
            # grow the step, but keep it aligned to a multiple of its length
            level = max(level - 1, 0)
            while level < levels and t_units % (unit >> level) != 0:
                level += 1
        probe = probe1
        t = t_units / unit * h
        E = float(z[:n] @ plant.energy_matrix @ z[:n])
        tally.watch_energy(t, E)
        if t_units % out_units == 0:
            tally.record(t, z[:n], probe[2 * m : 3 * m], probe[3 * m : 4 * m])
        if t_units >= rec_units and E <= energy_tol * E0:
            ended_by = "energy_tolerance"
            break
        if (
            not power_split
            and t_units >= rec_units
            and not any(region.pattern)
            and loop.in_invariant_set(z[:n])
        ):
            ended_by = "invariant_set"
            break
    t = t_units / unit * h
    if tally.times[-1] != t:
        tally.record(t, z[:n], probe[2 * m : 3 * m], probe[3 * m : 4 * m])
    return tally.finish(t, z[:n], ended_by, integrator="exact", regions=len(cache.visited), step=h)
