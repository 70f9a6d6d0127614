"""Exact piecewise-affine propagation of the saturated loop (the default integrator).

Within a saturation region the solution and every quadratic index are exact
matrix-exponential expressions (see :mod:`.regions`), so the stiff motor pole
costs nothing. The only approximation is *where* a motor enters or leaves
saturation: steps are halved (down to ``h 2^-levels``) until each accepted step
stays inside one region, checked at its end and along the cubic Hermite
interpolant of the commanded voltage. Time is kept as an integer count of the
finest step, so steps stay aligned and outputs fall on an exact grid.

Once the state enters an ellipsoid ``x'Px <= c`` that lies inside the linear
region (``P`` a Lyapunov matrix of the unsaturated loop), no motor can saturate
again: the rest is linear and is stepped in vectorised blocks, or, when only the
indices are wanted, added exactly from Lyapunov equations.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from .loop import ClosedLoop
from .regions import Region, RegionCache
from .result import SimulationResult
from .tally import Tally

__all__ = ["run_exact", "default_step"]

_S = np.array([0.25, 0.5, 0.75])
# cubic Hermite basis at interior points, applied to [g0, tau g0', g1, tau g1']
_HB = np.stack([2 * _S**3 - 3 * _S**2 + 1, _S**3 - 2 * _S**2 + _S, -2 * _S**3 + 3 * _S**2, _S**3 - _S**2], axis=1)
_BLOCK = 256


def default_step(loop: ClosedLoop, out_dt: float) -> float:
    """About 12 steps per period of the fastest lightly damped (zeta < 0.5) oscillation."""
    lam = np.concatenate([np.linalg.eigvals(loop.Acl), np.linalg.eigvals(loop.plant.A)])
    light = lam[np.abs(lam.imag) > np.sqrt(3.0) * np.abs(lam.real)]  # zeta < 0.5
    w = np.abs(light.imag).max() if light.size else 0.0
    return min(out_dt, 2 * math.pi / w / 12) if w > 0 else out_dt


def _stays(pattern: NDArray, vmax: NDArray, finite: NDArray, pr0: NDArray, pr1: NDArray, m: int, tau: float) -> bool:
    """Does the commanded voltage stay within the region over the step?"""
    g = np.concatenate([pr0[:m], tau * pr0[m : 2 * m], pr1[:m], tau * pr1[m : 2 * m]]).reshape(4, m)
    vals = _HB @ g  # three interior estimates
    lo = np.minimum(vals.min(axis=0), pr1[:m])
    hi = np.maximum(vals.max(axis=0), pr1[:m])
    tol = 1e-12 * vmax
    lin = pattern == 0
    up = pattern > 0
    down = pattern < 0
    if (lin & finite & ((hi > vmax + tol) | (lo < -vmax - tol))).any():
        return False
    return not ((up & (lo < vmax - tol)) | (down & (hi > -vmax + tol))).any()


def _block_states(region: Region, z: NDArray, steps: int, level: int) -> NDArray:
    """``steps + 1`` states from ``z`` by repeated level-``level`` steps, shape ``(steps+1, n+1)``."""
    phi = region.phi(level)
    Z = np.empty((steps + 1, z.size))
    Z[0] = z
    for j in range(steps):
        Z[j + 1] = phi @ Z[j]
    return Z


def _block_integrals(region: Region, level: int, start: NDArray) -> NDArray:
    X = region.X(level)  # (k*(n+1), n+1)
    k = X.shape[0] // X.shape[1]
    return np.einsum("skj,sj->sk", (start @ X.T).reshape(start.shape[0], k, -1), start)


def _first_exit(pattern, vmax, finite, PR, m, tau) -> int:
    """Index of the first step of a block whose command leaves the (linear) region, or -1."""
    u0, du0, u1, du1 = PR[:-1, :m], PR[:-1, m : 2 * m], PR[1:, :m], PR[1:, m : 2 * m]
    interior = np.einsum("pc,csm->psm", _HB, np.array([u0, tau * du0, u1, tau * du1]))
    peak = np.maximum(np.abs(u1), np.abs(interior).max(axis=0))  # (s, m)
    bad = np.any(finite & (peak > vmax * (1 + 1e-12)), axis=1)
    return int(np.argmax(bad)) if bad.any() else -1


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
    ``t_record``), the loop provably stops saturating (indices-only runs), or ``t_max``."""
    plant = loop.plant
    n, m = plant.n_states, plant.n_motors
    # a power-of-two number of steps per output interval lets the linear phase coarsen up to it
    per_out = 1 << max(0, math.ceil(math.log2(out_dt / (h or default_step(loop, out_dt)) - 1e-9)))
    h = out_dt / per_out
    cache = RegionCache(plant.A, plant.B, loop.K, loop.V_max, loop.forms, loop.current_matrix, h, levels)
    names = cache.names
    p_idx = np.array([names.index(f"P{k}") for k in range(m)], dtype=int)
    vmax = np.asarray(loop.V_max, dtype=float)
    finite = np.isfinite(vmax)
    unit = 1 << levels  # finest steps per h
    max_units = int(math.ceil(t_max / h - 1e-9)) * unit
    rec_units = int(math.ceil(t_record / h - 1e-9)) * unit
    out_units = per_out * unit
    WE = plant.energy_matrix
    E0 = None

    z = np.append(np.asarray(x0, dtype=float), 1.0)
    tally = Tally(loop, x0, names, power_split=power_split)
    E0 = tally.E0
    region = cache[cache.classify(loop.command(z[:n]))]
    pr = region.probe @ z
    tally.record(0.0, z[:n], pr[2 * m : 3 * m], pr[3 * m : 4 * m])
    t_units = 0
    level = levels  # start finely: the motors react in microseconds
    ended_by = "time_limit"
    pattern = np.array(region.pattern)

    def record_block(Z, PR, t0_units, count):
        for j in range(1, count + 1):
            tu = t0_units + j * unit
            if tu % out_units == 0:
                tally.record(tu / unit * h, Z[j, :n], PR[j, 2 * m : 3 * m], PR[j, 3 * m : 4 * m])

    while t_units < max_units:
        if level == 0 and not pattern.any():
            # unsaturated: step a block at once and stop at the first step that leaves the region
            steps = min(_BLOCK, (max_units - t_units) // unit)
            Z = _block_states(region, z, steps, 0)
            PR = Z @ region.probe.T
            exit_at = _first_exit(pattern, vmax, finite, PR, m, h)
            E = np.einsum("si,ij,sj->s", Z[1:, :n], WE, Z[1:, :n])
            t = (t_units + unit * np.arange(1, steps + 1)) / unit * h
            stop = np.nonzero((t * unit / h >= rec_units - 0.5) & (E <= energy_tol * E0))[0]
            count = steps if exit_at < 0 else exit_at
            if stop.size and stop[0] < count:
                count = int(stop[0]) + 1
            if count:
                tally.add_block(h, region.pattern, _block_integrals(region, 0, Z[:count]), p_idx, PR[: count + 1], m)
                tally.watch_block(t[:count], E[:count])
                record_block(Z, PR, t_units, count)
                t_units += count * unit
                z, pr = Z[count], PR[count]
            if stop.size and stop[0] < count + (exit_at >= 0):
                ended_by = "energy_tolerance"
                break
            if exit_at >= 0:
                level = 1
            elif loop.in_invariant_set(z[:n]):
                ended_by = "invariant_set"
                break
            continue
        tau = h * 2.0**-level
        z1 = region.phi(level) @ z
        pr1 = region.probe @ z1
        if not _stays(pattern, vmax, finite, pr, pr1, m, tau) and level < levels:
            level += 1
            continue
        integrals = (region.X(level) @ z).reshape(len(names), -1) @ z
        tally.add_step(tau, region.pattern, integrals, p_idx, pr, pr1, m)
        t_units += unit >> level
        z = z1
        new = cache.classify(pr1[:m])
        if new != region.pattern:
            region = cache[new]
            pattern = np.array(new)
            tally.n_switches += 1
            pr1 = region.probe @ z
            level = levels
        else:  # grow the step, keeping it aligned to a multiple of its own length
            level = max(level - 1, 0)
            while level < levels and t_units % (unit >> level):
                level += 1
        pr = pr1
        t = t_units / unit * h
        E = float(z[:n] @ WE @ z[:n])
        tally.watch_energy(t, E)
        if t_units % out_units == 0:
            tally.record(t, z[:n], pr[2 * m : 3 * m], pr[3 * m : 4 * m])
        if t_units >= rec_units and E <= energy_tol * E0:
            ended_by = "energy_tolerance"
            break
    if ended_by == "invariant_set" and (power_split or t_units < rec_units):
        t_units, z, ended_by = _linear_phase(
            loop, tally, region, z, t_units, unit, h, out_units, max_units, rec_units, energy_tol, p_idx
        )
    t = t_units / unit * h
    if tally.times[-1] != t:
        pr = region.probe @ z
        tally.record(t, z[:n], pr[2 * m : 3 * m], pr[3 * m : 4 * m])
    return tally.finish(t, z[:n], ended_by, integrator="exact", regions=len(cache.visited), step=h)


def _linear_phase(loop, tally, region, z, t_units, unit, h, out_units, max_units, rec_units, energy_tol, p_idx):
    """The loop can no longer saturate: step it in blocks, coarsening the step (by powers of two,
    never past the output interval) as the fast modes die out."""
    plant = loop.plant
    n, m = plant.n_states, plant.n_motors
    WE = plant.energy_matrix
    E0 = tally.E0
    max_coarse = int(math.log2(out_units // unit)) + 10  # beyond the output interval only after t_record
    while t_units < max_units:
        w = loop.relevant_frequency(z[:n])
        step = h if w <= 0 else 2 * math.pi / w / 16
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
        E = np.einsum("si,ij,sj->s", Z[1:, :n], WE, Z[1:, :n])
        tu = t_units + size * np.arange(1, steps + 1)
        t = tu / unit * h
        stop = np.nonzero((tu >= rec_units) & (E <= energy_tol * E0))[0]
        count = int(stop[0]) + 1 if stop.size else steps
        tally.add_block(h * 2**k, region.pattern, _block_integrals(region, -k, Z[:count]), p_idx, PR[: count + 1], m)
        tally.watch_block(t[:count], E[:count])
        for j in range(count):
            if tu[j] % out_units == 0 or size > out_units:
                tally.record(t[j], Z[j + 1, :n], PR[j + 1, 2 * m : 3 * m], PR[j + 1, 3 * m : 4 * m])
        t_units += count * size
        z = Z[count]
        if stop.size:
            return t_units, z, "energy_tolerance"
    return t_units, z, "time_limit"
