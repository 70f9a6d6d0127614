"""A sampled (digital) full-state controller with the amplifier's current limit, exact hold by hold.

The controller is that of :mod:`.sampled` (the command from the state sampled at ``t_k = k / f_s``,
``V_k = sat(-K x_k)``, or ``sat(-K x_{k-1})`` with a one-sample delay, ``V_0 = 0``; held until
``t_{k+1}``). The amplifier's current limit (:mod:`.hardware`) then clips the held command to the
window ``K_B omega(t) -+ R_a I_max`` and the result to the supply ``+-V_max``. Per motor that is, as
a function of its back-emf ``e = K_B omega``, one of five affine laws with breakpoints
``-V_max - R_a I_max <= V_k - R_a I_max <= V_k + R_a I_max <= V_max + R_a I_max``::

    e below all:          V = -V_max            (the supply wins: a motor back-driven past it)
    e in the lower edge:  V = e + R_a I_max     (i = +I_max)
    e in the window:      V = V_k               (|i| <= I_max: the held command)
    e in the upper edge:  V = e - R_a I_max     (i = -I_max)
    e above all:          V = +V_max

so while no motor's back-emf crosses a breakpoint, the loop is linear with a constant input: with
``D`` the motors at a current edge, ``V = D K_B S_x x + c`` (``c`` the constants above) and
``z = [x; c]``, ``z' = F_D z``, ``F_D = [[A + B D K_B S_x, B], [0, 0]]``, ``w = [x; V] = L_D z``. Each
piece is propagated exactly (``e^{F_D s}``) and every index over it is ``z' X z`` with ``X`` the
integral of :func:`.sampled.hold_integrals` for the forms ``L_D' W L_D`` (the study's forms over
``w``: one definition of each index). ``V`` is continuous across a switch (the law is continuous in
``e``), so the state is continuously differentiable there.

The switches are the back-emf reaching a breakpoint: a linear output of ``z`` on the analytic
solution. They are bracketed on the sub-grid of the power split (:func:`.sampled._widths`: graded
from the motor pole at the hold's start, then up to 16 per period of the fastest light oscillation, at most 64 per hold; a cell longer than half that period is always searched on 32 points), a
graze inside a cell (a peak of ``e`` between two cell ends, both inside) is checked at the
extremum, and each crossing is located by Brent's method on ``e(s) = row e^{F_D s} z`` to a few
ulps of the hold. The motor powers are split into drawn and returned per (sub-)cell by :class:`.sampled.PowerSplit`,
as in :mod:`.sampled` (the sub-grid graded again from each switch: the law's second derivative
jumps there, which starts the motor pole's transient as a held-voltage step does).

The run stops at the energy tolerance (checked at the samples) or ``t_max``. Once the sampled loop
provably cannot saturate again in voltage (:func:`.sampled._cannot_saturate`) and its currents stay
within the limit on every later sample and sub-grid point with a factor 2 to spare (the modal bound
of the sample map, like the voltage's, evaluated on the hold's sub-grid; checked every 64 holds),
the rest runs as the unlimited sampled loop in blocks (:func:`.sampled.linear_block`) and its exact
remainder is added at the end (a discrete Lyapunov equation, as :mod:`.sampled`).
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
import scipy.linalg as sla
from numpy.typing import NDArray

from .loop import ClosedLoop
from .result import SimulationResult
from .sampled import (PowerSplit, _F, _Hold, _cannot_saturate, _sample_map, _substeps, _widths, check_rate,
                      current_rows, discrete_lyapunov, hold_integrals, linear_block, modal_reach, sample_ended)
from .tally import Tally

__all__ = ["LimitedHold", "run_sampled_limited"]

#: The current bound's margin for adding the exact remainder: the modal bound of the later
#: currents on the sub-grid at most this fraction of ``I_max`` (the bound is read on a grid).
TAIL_MARGIN = 0.5
#: Equal points per sub-grid cell on which a flagged crossing is bracketed.
_FINE = 32
#: Switches per hold past which the hold is unresolved (a chattering law would never end).
_MAX_SWITCHES = 10_000


def _brentq(f, a, b, **kw):
    """:func:`scipy.optimize.brentq`, imported on first use (it costs 0.3 s at every CLI start-up)."""
    from scipy.optimize import brentq

    return brentq(f, a, b, **kw)


class _Mode:
    """The loop with the motors ``d`` (bool per motor) held at a current edge: its ``F``, the
    forms over ``z = [x; c]``, the rows of ``V``, ``i`` and the back-emf over ``z``, and each
    sub-grid width's ``e^{F d}`` and integrals (built once)."""

    def __init__(self, A, B, KS, G, forms: NDArray, P_idx: list[int], d: NDArray):
        n, m = B.shape
        D = np.diag(d.astype(float)) @ KS
        self.A_d, self.B = A + B @ D, B
        self.F = _F(self.A_d, B)
        L = np.block([[np.eye(n), np.zeros((n, m))], [D, np.eye(m)]])
        self.Wz = [L.T @ W @ L for W in forms]
        self.V = L[n:]
        self.i = G @ L
        self.emf = np.hstack([KS, np.zeros((m, m))])
        self.emf_rate = self.emf @ self.F
        self.splitter = PowerSplit(self.A_d, B, [self.Wz[j] for j in P_idx], self.V, self.i)
        self._cells: dict[float, tuple[NDArray, NDArray]] = {}

    def cell(self, width: float, cached: bool = True) -> tuple[NDArray, NDArray]:
        """``(e^{F s}, X(s) (forms, N, N))`` over ``s = width`` (s)."""
        if cached and width in self._cells:
            return self._cells[width]
        E, X = hold_integrals(self.A_d, self.B, self.Wz, width)
        out = (E, np.array(X))
        if cached:
            self._cells[width] = out
        return out


class LimitedHold:
    """One hold of the sampled loop with a current limit, exact (see the module docstring).

    :meth:`step` takes the state at a sample and the held command and returns the state at the
    next sample with everything the run accumulates over the hold.
    """

    def __init__(self, loop: ClosedLoop, h: float, I_max: float, power_split: bool = True):
        p = loop.plant
        self.n, self.m = p.n_states, p.n_motors
        self.h, self.I_max = h, float(I_max)
        self.A, self.B = p.A, p.B
        self.KS = np.diag(p.K_B) @ p.motor_speed_matrix  # back-emf e = K_B omega = KS x (V)
        self.RI = p.R_a * self.I_max  # the window's half width (V)
        self.vmax = loop.V_max
        self.G = loop.current_matrix
        self.names = list(loop.forms)
        self.forms = np.array([loop.forms[k] for k in self.names])
        self.split = power_split and self.m > 0
        self.P_idx = [self.names.index(f"P{j}") for j in range(self.m)] if self.split else []
        # the power split's sub-grid: from the hold's start as :mod:`.sampled`'s; after a switch,
        # graded again from it (a switch starts the motor pole's transient too: the law's second
        # derivative jumps), then the hold's uniform cells and what is left to its end
        self.widths = list(_widths(loop, h)) if power_split else [h]
        # a cell longer than half the fastest light period can hold a whole swing of the back-emf with the
        # same slope sign at both ends: such cells are always searched on the fine points (_root)
        w_fast = loop.fastest_light_oscillation
        self.wide = math.pi / w_fast if w_fast > 0 else math.inf
        F = _F(p.A, p.B)
        rate = float(np.abs(np.linalg.eigvals(F)).max()) if F.size else 0.0
        self.uniform = h / _substeps(loop, h) if power_split else h
        self.first = 0.0625 / rate if rate > 0 and power_split else self.uniform
        self._standard = set(self.widths) | {self.uniform}
        d = self.first
        while d < self.uniform:
            self._standard.add(d)
            d *= 2
        self._modes: dict[tuple[bool, ...], _Mode] = {}
        self.n_switches = 0

    def mode(self, region: NDArray) -> _Mode:
        d = (region == 1) | (region == 3)
        key = tuple(bool(v) for v in d)
        if key not in self._modes:
            self._modes[key] = _Mode(self.A, self.B, self.KS, self.G, self.forms, self.P_idx, d)
        return self._modes[key]

    def breakpoints(self, u: NDArray) -> NDArray:
        """``(m, 4)`` back-emf breakpoints (V) of the held command ``u`` (see the module docstring)."""
        return np.stack([-self.vmax - self.RI, u - self.RI, u + self.RI, self.vmax + self.RI], axis=1)

    def constants(self, region: NDArray, u: NDArray) -> NDArray:
        """``c`` of ``V = D e + c`` per motor in ``region`` (0..4)."""
        table = np.stack([-self.vmax, self.RI, u, -self.RI, self.vmax], axis=1)
        return table[np.arange(self.m), region]

    def region(self, e: NDArray, bp: NDArray) -> NDArray:
        """Each motor's law (0..4) at back-emf ``e``: the breakpoints below it (the window closed)."""
        r = np.where(e < bp[:, 1], (e >= bp[:, 0]).astype(int), np.where(e <= bp[:, 2], 2, 3 + (e > bp[:, 3])))
        return r.astype(int)

    def applied(self, x: NDArray, u: NDArray) -> tuple[NDArray, NDArray]:
        """The applied voltages (V) and currents (A) at state ``x`` under the held command ``u``."""
        bp = self.breakpoints(u)
        r = self.region(self.KS @ x, bp)
        mode = self.mode(r)
        z = np.concatenate([x, self.constants(r, u)])
        return mode.V @ z, mode.i @ z

    def step(self, x: NDArray, u: NDArray) -> dict:
        """Propagate one hold from ``x`` under the held command ``u`` (V).

        Returns a dict: ``x`` (the state at the next sample), ``acc`` (every form's integral, in
        :attr:`names`' order), ``drawn``/``returned`` (J per motor), ``sat_time`` (s per motor held
        off its command by the supply or the current limit), ``sat_any`` (s), ``peak_i`` (A: on the
        sub-grid, at the switches and at the extrema inside a cell on the supply) and ``peak_V`` (V,
        on the sub-grid and at the switches)."""
        m = self.m
        bp = self.breakpoints(u)
        r = self.region(self.KS @ x, bp)
        clipped = np.abs(u) >= self.vmax * (1 - 1e-12)
        z = np.concatenate([x, self.constants(r, u)])
        out = {"acc": np.zeros(len(self.names)), "drawn": np.zeros(m), "returned": np.zeros(m),
               "sat_time": np.zeros(m), "sat_any": 0.0, "peak_i": 0.0, "peak_V": np.zeros(m)}
        t, cells, switches = 0.0, self.widths, 0
        while True:
            mode = self.mode(r)
            Z = [z]
            Xs = []
            for w in cells:
                E, X = mode.cell(w, cached=w in self._standard)
                Xs.append((w, X))
                Z.append(E @ Z[-1])
            Z = np.array(Z)
            hit = self._first_crossing(mode, Z, cells, bp, r)
            if hit is None:
                self._add(out, mode, Z, Xs, r, clipped)
                z = Z[-1]
                break
            c, s, k, up = hit
            self._add(out, mode, Z[: c + 1], Xs[:c], r, clipped)
            E, X = mode.cell(s, cached=False)
            z_s = E @ Z[c]
            self._add(out, mode, np.array([Z[c], z_s]), [(s, X)], r, clipped)
            t = math.fsum([t, *cells[:c], s])
            r = self._next_region(r, k, up, bp)
            self.n_switches += 1
            switches += 1
            if switches > _MAX_SWITCHES:
                raise ArithmeticError(f"sampled: the current limit switched over {_MAX_SWITCHES} times in one hold "
                                      "(unresolved)")
            z = np.concatenate([z_s[: self.n], self.constants(r, u)])  # V continuous: the new law's c
            if self.h - t <= 1e-15 * self.h:
                break
            cells = self._grid(t)
        out["x"] = z[: self.n]
        return out

    def _grid(self, t: float) -> list[float]:
        """The sub-grid's cells from a switch at ``t`` (s into the hold) to the hold's end."""
        if not self.split:
            return [self.h - t]
        graded, d, pos = [], self.first, t
        while d < self.uniform and pos + d < self.h:
            graded.append(d)
            pos += d
            d *= 2
        count = max(0, math.floor((self.h - pos) / self.uniform + 1e-9))
        rest = self.h - pos - count * self.uniform
        cells = graded + [self.uniform] * count
        if rest > 1e-12 * self.uniform or not count:
            cells.append(rest)
        else:  # the last uniform cell ends at the hold's end
            cells[-1] += rest
        return cells

    def _next_region(self, r: NDArray, k: int, up: bool, bp: NDArray) -> NDArray:
        r = r.copy()
        nxt = r[k] + (1 if up else -1)
        while 1 <= nxt <= 3 and nxt != 2 and bp[k, nxt - 1] >= bp[k, nxt]:  # an empty edge (u at the supply)
            nxt += 1 if up else -1
        r[k] = nxt
        return r

    def _first_crossing(self, mode: _Mode, Z: NDArray, widths: list[float], bp: NDArray, r: NDArray):
        """``(cell, s, motor, up)`` of the first breakpoint crossing in the cells between ``Z``'s
        rows (``s`` into the cell, s), or ``None``."""
        m = self.m
        e, de = Z @ mode.emf.T, Z @ mode.emf_rate.T  # (cells+1, m)
        hi = np.where(r < 4, bp[np.arange(m), np.minimum(r, 3)], np.inf)
        lo = np.where(r > 0, bp[np.arange(m), np.maximum(r - 1, 0)], -np.inf)
        found = None
        for sign, level in ((1.0, hi), (-1.0, lo)):
            g, dg = sign * (e - level), sign * de  # > 0: past the breakpoint
            w = np.array(widths)[:, None]
            out_end = g[1:] > 0
            peak = ((dg[:-1] > 0) & (dg[1:] < 0)
                    & (np.maximum(g[:-1], g[1:]) + w * np.maximum(np.abs(dg[:-1]), np.abs(dg[1:])) > 0))
            graze = (g[1:] <= 0) & (g[:-1] <= 0) & (peak | (w > self.wide))
            for c, k in zip(*np.nonzero(out_end | graze)):
                if found is not None and c > found[0]:
                    break
                s = self._root(mode, Z[c], sign, level[k], k, widths[c])
                if s is not None and (found is None or (c, s) < found[:2]):
                    found = (int(c), s, int(k), sign > 0)
        return found

    def _root(self, mode: _Mode, z0: NDArray, sign: float, level: float, k: int, width: float):
        """The first ``s`` in ``[0, width]`` where ``sign (e_k(s) - level)`` turns positive, or ``None``
        (a graze that stays inside): bracketed on 32 equal points of the cell, then Brent's method on
        the exact solution; a graze between two points is checked at the extremum of ``e_k``."""
        F, row, rate_row = mode.F, mode.emf[k], mode.emf_rate[k]

        def g(s: float) -> float:
            return sign * (row @ (sla.expm(F * s) @ z0) - level)

        def dg(s: float) -> float:
            return sign * (rate_row @ (sla.expm(F * s) @ z0))

        tol = dict(xtol=1e-15 * self.h, rtol=4 * np.finfo(float).eps, maxiter=200)
        d = width / _FINE
        E1 = sla.expm(F * d)
        Zs = [z0]
        for _ in range(_FINE):
            Zs.append(E1 @ Zs[-1])
        Zs = np.array(Zs)
        gs, dgs = sign * (Zs @ row - level), sign * (Zs @ rate_row)
        if gs[0] >= 0 and dgs[0] > 0:  # on the breakpoint and leaving (just switched onto it, or rounding)
            return 0.0
        gs[0] = min(gs[0], 0.0)  # on it and moving inside: the crossing is a later one
        for i in range(1, _FINE + 1):
            a, b = (i - 1) * d, i * d
            if gs[i] > 0:
                return a if gs[i - 1] >= 0 else _brentq(g, a, b, **tol)
            if dgs[i - 1] > 0 and dgs[i] < 0 and max(gs[i - 1], gs[i]) + d * max(dgs[i - 1], -dgs[i]) > 0:
                top = _brentq(dg, a, b, **tol)  # a graze: the extremum of e_k between two points
                if g(top) > 0:
                    return _brentq(g, a, top, **tol)
        return None

    def _peak_inside(self, mode: _Mode, Z: NDArray, cells: list, r: NDArray) -> float:
        """Largest ``|i|`` (A) at an extremum inside a cell of a motor on the supply (law 0 or 4; in
        the window ``|i| <= I_max`` and on an edge ``|i| = I_max``): where ``di/dt`` changes sign
        between the cell's ends, located by Brent's method on the exact solution."""
        supply = np.nonzero((r == 0) | (r == 4))[0]
        if not supply.size:
            return 0.0
        di_rows = mode.i[supply] @ mode.F
        rate = Z @ di_rows.T  # (cells+1, motors on the supply)
        peak = 0.0
        tol = dict(xtol=1e-15 * self.h, rtol=4 * np.finfo(float).eps, maxiter=200)
        for c, j in zip(*np.nonzero(rate[:-1] * rate[1:] < 0)):
            z0, row = Z[c], di_rows[j]
            s = _brentq(lambda s: row @ (sla.expm(mode.F * s) @ z0), 0.0, cells[c][0], **tol)
            peak = max(peak, abs(float(mode.i[supply[j]] @ (sla.expm(mode.F * s) @ z0))))
        return peak

    def _add(self, out: dict, mode: _Mode, Z: NDArray, cells: list, r: NDArray, clipped: NDArray) -> None:
        """Accumulate the cells between ``Z``'s rows (one law ``mode``)."""
        if not cells:
            return
        starts, ends = Z[:-1], Z[1:]
        X = np.array([X for _, X in cells])  # (cells, forms, N, N)
        out["acc"] += np.einsum("cfij,ci,cj->f", X, starts, starts)
        span = sum(w for w, _ in cells)
        sat = (r != 2) | clipped
        out["sat_time"] += span * sat
        out["sat_any"] += span * bool(sat.any())
        out["peak_i"] = max(out["peak_i"], float(np.abs(Z @ mode.i.T).max(initial=0.0)), self._peak_inside(mode, Z, cells, r))
        out["peak_V"] = np.maximum(out["peak_V"], np.abs(Z @ mode.V.T).max(axis=0))
        if not self.split:
            return
        tot = np.einsum("ckij,ci,cj->ck", X[:, self.P_idx], starts, starts)  # (cells, m)
        widths = np.array([w for w, _ in cells])
        for w in np.unique(widths):  # one width at a time
            sel = widths == w
            a = mode.splitter.drawn(starts[sel], ends[sel], tot[sel], float(w))
            out["drawn"] += a.sum(axis=0)
            out["returned"] += (tot[sel] - a).sum(axis=0)


def run_sampled_limited(loop: ClosedLoop, x0: NDArray, rate: float, delay: bool = False, *, t_max: float,
                        energy_tol: float, t_record: float = 0.0, out_dt: float = 0.01, power_split: bool = True,
                        progress: Callable[[float, float], None] | None = None,
                        blocks: bool = True) -> SimulationResult:
    """Run the sampled loop with ``loop.hardware.current_limit`` from ``x0`` at ``rate`` (Hz) until
    the energy is below ``energy_tol E0`` (after ``t_record``) or ``t_max``, exact hold by hold
    (see the module docstring); once no limit can act again, in blocks of the plain sampled loop
    (``blocks=False``: hold by hold to the end, for the tests), and its exact remainder added."""
    p = loop.plant
    if getattr(p, "physical", p) is not p:
        raise ValueError("controller: a sampled controller needs a full-state gain (lqr, energy_lqr)")
    hw = loop.hardware
    if hw is None or hw.current_limit is None or hw.stroke_limit is not None or not hw.linear_tail:
        raise ValueError("hardware: the exact sampled run models the current limit alone "
                         f"({hw.describe() if hw is not None else 'none'}); use method='radau'")
    h = 1.0 / check_rate(rate)
    m = p.n_motors
    I_max = hw.current_limit
    hold = LimitedHold(loop, h, I_max, power_split)
    names = hold.names
    K, vmax = loop.K, loop.V_max
    tally = Tally(loop, x0, names, power_split=power_split)
    E0, WE = tally.E0, p.energy_matrix
    every = max(1, int(round(out_dt / h)))
    acc = np.zeros(len(names))
    drawn, returned = np.zeros(m), np.zeros(m)
    sat_time, sat_any = np.zeros(m), 0.0
    x = np.asarray(x0, float).copy()
    V = np.zeros(m) if delay else np.clip(-K @ x, -vmax, vmax)
    peak_i = float(np.abs(hold.applied(x, V)[1]).max(initial=0.0))
    k_max = int(math.ceil(t_max / h - 1e-9))
    ended_by, k = "time_limit", 0
    free = _Free(loop, h, delay, I_max)
    linear = False
    while k < k_max:
        if blocks and not linear and k % 64 == 0:
            linear = free.no_limit_ahead(x, V)
        if linear:  # no limit can act again: blocks of the plain sampled loop (:func:`.sampled.linear_block`)
            a, dr, rt, b_used, x, V, done, w = linear_block(free.hold, free.M, tally, x, V, k, min(512, k_max - k), h,
                                                            delay=delay, every=every, t_record=t_record,
                                                            energy_tol=energy_tol)
            acc += a
            drawn += dr
            returned += rt
            peak_i = max(peak_i, free.peak_current(w))
            k += b_used
            if progress is not None:
                progress(k * h, t_max)
            if done:
                ended_by = "energy_tolerance"
                break
            continue
        if k % every == 0:
            tally.record(k * h, x, *hold.applied(x, V))
        tally.peak_cmd = np.maximum(tally.peak_cmd, np.abs(K @ x))
        st = hold.step(x, V)
        acc += st["acc"]
        drawn += st["drawn"]
        returned += st["returned"]
        sat_time += st["sat_time"]
        sat_any += st["sat_any"]
        peak_i = max(peak_i, st["peak_i"])
        tally.peak_V = np.maximum(tally.peak_V, st["peak_V"])
        x_next = st["x"]
        V = np.clip(-K @ (x if delay else x_next), -vmax, vmax)
        x = x_next
        k += 1
        t = k * h
        if progress is not None:
            progress(t, t_max)
        if sample_ended(tally, float(x @ WE @ x), t, E0, rate, t_record, energy_tol):
            ended_by = "energy_tolerance"
            break
    t_end = k * h
    tally.record(t_end, x, *hold.applied(x, V))
    tally.add_sums(acc, drawn=drawn, returned=returned, sat_time=sat_time, sat_any=sat_any)
    tally.n_switches = hold.n_switches
    tail = free.tail(x, V) if linear or free.no_limit_ahead(x, V) else None
    if tail is not None:
        tally.bound_tail_current(free.current_bound(free._z(x, V)), t_end, peak_i)
    return tally.finish(t_end, x, ended_by, integrator="sampled exact (current limit)", own_tail=tail, step=h,
                        peak_current_A=peak_i)


class _Free:
    """The sampled loop with no limit acting (:mod:`.sampled`'s holds and sample map): whether no
    limit can act again from a sample, its blocks, and its exact remainder."""

    def __init__(self, loop: ClosedLoop, h: float, delay: bool, I_max: float):
        p = loop.plant
        self.loop, self.delay, self.I_max = loop, delay, I_max
        self.hold = _Hold(loop, h, True)  # its sub-grid: where the currents are bounded
        self.M, self.Xh, self.S = _sample_map(p.A, p.B, loop.K, self.hold, delay)
        self.stable = bool(np.max(np.abs(np.linalg.eigvals(self.M))) < 1)
        self.C = current_rows(self.hold, loop.current_matrix, loop.K, delay)  # (points m, dim z)
        self.G = loop.current_matrix

    def _z(self, x: NDArray, V: NDArray) -> NDArray:
        return np.concatenate([x, V]) if self.delay else x

    def no_limit_ahead(self, x: NDArray, V: NDArray) -> bool:
        """True if, from the sample ``(x, V)``, the sampled loop provably never saturates in voltage
        (:func:`.sampled._cannot_saturate`) and the modal bound of its currents on the sub-grid of
        every later hold is within ``TAIL_MARGIN I_max``."""
        vmax = self.loop.V_max
        if not self.stable or not np.all(np.abs(V) < vmax):
            return False
        z = self._z(x, V)
        if not _cannot_saturate(self.M, self.loop.K, self.S, z, vmax):
            return False
        return self.current_bound(z) <= TAIL_MARGIN * self.I_max

    def current_bound(self, z: NDArray) -> float:
        """Bound (A) on every motor's ``|i|`` on the sub-grid of every hold from the sample ``z`` on
        (:func:`.sampled.modal_reach`)."""
        return float(modal_reach(self.M, self.C, z).max(initial=0.0))

    def peak_current(self, w: NDArray) -> float:
        """Largest ``|i|`` (A) on the sub-grid of the holds starting at ``w`` ``(holds, n+m)``."""
        N = w.shape[1]
        W = w @ self.hold.Esub.reshape(-1, N).T  # (holds, points N)
        return float(np.abs(W.reshape(-1, N) @ self.G.T).max(initial=0.0))

    def tail(self, x: NDArray, V: NDArray) -> dict[str, float]:
        """Every form's exact remainder from the sample ``(x, V)`` on (a discrete Lyapunov equation)."""
        z = self._z(x, V)
        Y = [discrete_lyapunov(self.M, X) for X in self.Xh]
        return {name: float(z @ Yf @ z) for name, Yf in zip(self.hold.names, Y)}
