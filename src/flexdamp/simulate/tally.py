"""Book-keeping shared by the integrators: indices, power split, saturation, series, tail."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .loop import ClosedLoop
from ..metrics.indices import Indices, energy_audit
from .result import ResultLabels, RunStats, SimulationResult

__all__ = ["Tally", "positive_part", "power_derivatives", "quintic_midpoint"]

_GRID = np.linspace(0.0, 1.0, 33)
# quintic Hermite basis as polynomial coefficients (rows: s^0..s^5) for
# [f0, tau f0', tau^2 f0'', f1, tau f1', tau^2 f1'']
_QUINTIC = np.array([
    [1, 0, 0, 0, 0, 0],
    [0, 1, 0, 0, 0, 0],
    [0, 0, 0.5, 0, 0, 0],
    [-10, -6, -1.5, 10, -4, 0.5],
    [15, 8, 1.5, -15, 7, -1],
    [-6, -3, -0.5, 6, -3, 0.5],
])
_POW = _GRID[:, None] ** np.arange(6)  # (33, 6)
_ANTI = _GRID[:, None] ** np.arange(1, 7) / np.arange(1, 7)  # antiderivative basis
_EXP = np.arange(6)


def positive_part(total, p0, d0, dd0, p1, d1, dd1, tau):
    """Split exact step integrals ``total`` of powers ``p`` (arrays over motors, or steps x
    motors) into drawn (> 0) and returned (< 0) parts.

    The power's shape over the step is its quintic Hermite interpolant (exact end values
    and first and second derivatives); its positive part is integrated exactly, with the
    roots located on a 32-cell grid and refined by Newton steps. The parts are then
    corrected so they add up to ``total``.
    """
    total = np.asarray(total, dtype=float)
    shape = total.shape
    a, vals = _interpolant(p0, d0, dd0, p1, d1, dd1, tau)
    flat = total.reshape(-1)
    positive = vals > 0
    every = positive.all(axis=0)
    drawn = np.where(every, flat, 0.0)  # the sign kept: the whole integral to one side
    mixed = np.nonzero(positive.any(axis=0) & ~every)[0]
    if mixed.size:  # only the steps whose power changes sign
        drawn[mixed] = _mixed_part(flat[mixed], a[:, mixed], vals[:, mixed], positive[:, mixed], tau)
    return drawn.reshape(shape), (flat - drawn).reshape(shape)


def _interpolant(p0, d0, dd0, p1, d1, dd1, tau):
    """The power's quintic Hermite interpolant over each step: coefficients ``(6, K)`` and values on the grid ``(33, K)``."""
    f = np.array([p0, tau * d0, tau**2 * dd0, p1, tau * d1, tau**2 * dd1], dtype=float).reshape(6, -1)
    a = _QUINTIC @ f
    return a, _POW @ a


_MID = 0.5 ** np.arange(6) @ _QUINTIC  # the basis at s = 1/2, on [f0, tau f0', tau^2 f0'', f1, ...]


def quintic_midpoint(p0, d0, dd0, p1, d1, dd1, tau):
    """The power's quintic Hermite interpolant (:func:`positive_part`'s) at the step's midpoint."""
    w = _MID
    return w[0] * p0 + w[1] * tau * d0 + w[2] * tau**2 * dd0 + w[3] * p1 + w[4] * tau * d1 + w[5] * tau**2 * dd1


def _powers(r, count):
    """``r ** k`` for ``k < count``, rows ``(count, len(r))``, by products (not ``pow``, 20x slower)."""
    return np.vander(r, count, increasing=True).T


def _mixed_part(flat, a, vals, positive, tau):
    """:func:`positive_part`'s drawn energy of steps whose interpolant changes sign."""
    prim = _ANTI @ a  # antiderivative on the grid
    cell = prim[1:] - prim[:-1]
    lo, hi = positive[:-1], positive[1:]
    pos = np.where(lo & hi, cell, 0.0)
    idx = np.nonzero(lo != hi)
    s0 = _GRID[idx[0]]
    flo, fhi = vals[:-1][idx], vals[1:][idx]
    coef = a[:, idx[1]]  # (6, k)
    r = s0 - flo / (fhi - flo) / (len(_GRID) - 1)  # secant, then Newton on the quintic
    for _ in range(3):
        pw = _powers(r, 6)
        fr = np.sum(coef * pw, axis=0)
        dfr = np.sum(coef[1:] * _EXP[1:, None] * pw[:-1], axis=0)
        r = np.clip(r - fr / np.where(dfr != 0, dfr, 1.0), s0, s0 + 1.0 / (len(_GRID) - 1))
    F = np.sum(coef * (_powers(r, 6) * r) / (_EXP[:, None] + 1), axis=0)
    pos[idx] = np.where(flo > 0, F - prim[:-1][idx], prim[1:][idx] - F)
    pos = pos.sum(axis=0) * tau
    neg = cell.sum(axis=0) * tau - pos
    span = pos - neg
    wpos = np.divide(pos, span, out=(flat >= 0).astype(float), where=span > 0)
    delta = flat - (pos + neg)
    # neg == 0 exactly when the interpolant is >= 0 on the whole step, pos == 0 when <= 0
    return np.where(neg == 0, flat, np.where(pos == 0, 0.0, pos + delta * wpos))


def power_derivatives(probe: NDArray, layout) -> tuple[NDArray, NDArray, NDArray]:
    """Motor powers ``p = V i`` (W) and their first two time derivatives from probes (last axis,
    laid out as ``layout``, a :class:`~.exact.probe.ProbeLayout`, says)."""
    V, i = probe[..., layout.voltage], probe[..., layout.current]
    dV, di = probe[..., layout.voltage_rate], probe[..., layout.current_rate]
    ddV, ddi = probe[..., layout.voltage_accel], probe[..., layout.current_accel]
    return V * i, dV * i + V * di, ddV * i + 2 * dV * di + V * ddi



#: Energy left at a run's end (share of E0) above which the tail's one-sided J_P_drawn and J_P_abs are said
#: to be lower bounds (below it they move by less than about that share of E0).
TAIL_SPLIT_SHARE = 1e-3

class Tally:
    """Accumulates one run; :meth:`finish` turns it into a :class:`SimulationResult`."""

    def __init__(self, loop: ClosedLoop, x0: NDArray, names: list[str], *, power_split: bool):
        self.loop = loop
        self.names = names
        self.power_split = power_split
        p = loop.plant
        m = p.n_motors
        self.acc = np.zeros(len(names))
        self.drawn = np.zeros(m)
        self.returned = np.zeros(m)
        self.sat_time = np.zeros(m)
        self.sat_any = 0.0
        self.peak_V = np.zeros(m)
        self.peak_I = 0.0  # largest |i| (A) of any motor at the samples and steps the engine shows the tally
        self.peak_cmd = np.abs(loop.command(x0))
        self.n_switches = 0
        self._switches: list[tuple[float, tuple[int, ...]]] = []  # (t, pattern entered), exact engine
        if not np.all(np.isfinite(x0)):
            raise ValueError("initial: the initial state must be finite (it holds NaN or inf)")
        self.E0 = float(p.energy(np.asarray(x0, float)))
        if not self.E0 > 0 and loop.forcing is None:  # a step or noise may start from rest
            raise ValueError("initial: the initial state holds no energy")
        self.work: float | None = None  # the external disturbance's work (J), set by a forced run
        self.t_1pct: float | None = None
        self._last = (0.0, self.E0)
        # time series, in chunks of rows (one per record call or block)
        self._series: list[tuple[NDArray, NDArray, NDArray, NDArray]] = []
        self.last_time: float | None = None
        self.notes: list[str] = []
        self.result: SimulationResult | None = None
        #: a run finished inside another (Radau's hand-over to the exact engine): the outer tally says what
        #: qualifies the whole run's tail (its time, energy and peak current), this one stays silent on it
        self.inner = False

    def entered(self, t: float, pattern: tuple[int, ...]) -> None:
        """The saturation pattern (per motor 0, +1 or -1) entered at ``t`` (s): the start's, then each switch's."""
        self._switches.append((t, pattern))

    def record(self, t: float, x: NDArray, V: NDArray, i: NDArray) -> None:
        """Store one output sample."""
        self._series.append((np.array([t], float), np.array(x)[None], np.array(V)[None], np.array(i)[None]))
        self.saw_current(i)
        self.last_time = t

    def record_many(self, t: NDArray, x: NDArray, V: NDArray, i: NDArray) -> None:
        """Store output samples ``t`` ``(s,)`` with rows ``x``, ``V``, ``i``."""
        self._series.append((np.array(t, float), np.array(x), np.array(V), np.array(i)))
        self.saw_current(i)
        self.last_time = float(t[-1])

    def saw_current(self, i: NDArray) -> None:
        """Armature currents ``i`` (A; any shape) the run passed through: the peak current keeps the largest."""
        self.peak_I = max(self.peak_I, float(np.abs(np.asarray(i, float)).max(initial=0.0)))

    def _stack(self, k: int) -> NDArray:
        return np.concatenate([part[k] for part in self._series])

    @property
    def times(self) -> NDArray:
        return self._stack(0)

    def add_step(self, tau, region, integrals, probe1, split=None) -> None:
        """One exact step of ``region``: ``integrals`` of every form, the probe at its end (laid
        out as ``region.layout`` says), and (with the power split) the motors' ``(drawn,
        returned)`` energies over it."""
        layout = region.layout
        self.acc += integrals
        if region.any_saturated:
            self.sat_time += tau * region.saturated
            self.sat_any += tau
        self.peak_cmd = np.maximum(self.peak_cmd, np.abs(probe1[layout.command]))
        self.peak_V = np.maximum(self.peak_V, np.abs(probe1[layout.voltage]))
        self.saw_current(probe1[layout.current])
        if split is not None:
            self.drawn += split[0]
            self.returned += split[1]

    def add_block(self, tau, region, totals, PR, split=None) -> None:
        """Many equal steps of one region at once: ``totals`` of every form ``(k,)``, probes
        ``PR`` ``(s+1, 8m)`` at the steps' ends (row 0: the start; laid out as ``region.layout``
        says), and the motors' ``(drawn, returned)`` energies summed over them."""
        s, layout = PR.shape[0] - 1, region.layout
        self.acc += totals
        if region.any_saturated:
            self.sat_time += s * tau * region.saturated
            self.sat_any += s * tau
        self.peak_cmd = np.maximum(self.peak_cmd, np.abs(PR[1:, layout.command]).max(axis=0))
        self.peak_V = np.maximum(self.peak_V, np.abs(PR[1:, layout.voltage]).max(axis=0))
        self.saw_current(PR[1:, layout.current])
        if split is not None:
            self.drawn += split[0]
            self.returned += split[1]

    def watch_block(self, t, E) -> None:
        if self.t_1pct is None:
            hit = np.nonzero(E <= 0.01 * self.E0)[0]
            if hit.size:
                j = int(hit[0])
                if j > 0:
                    self._last = (float(t[j - 1]), float(E[j - 1]))
                self.watch_energy(float(t[j]), float(E[j]))
        self._last = (float(t[-1]), float(E[-1]))

    def add_sums(self, integrals, drawn=None, returned=None, sat_time=None, sat_any=0.0) -> None:
        """For integrators that accumulate their own quadratures."""
        self.acc += integrals
        if drawn is not None:
            self.drawn += drawn
            self.returned += returned
        if sat_time is not None:
            self.sat_time += sat_time
            self.sat_any += sat_any

    def watch_energy(self, t: float, E: float) -> None:
        if self.t_1pct is None and E <= 0.01 * self.E0:
            t0, E0 = self._last
            target = 0.01 * self.E0
            if E0 > target and E > 0:  # interpolate log E between step ends
                frac = np.log(E0 / target) / np.log(E0 / E)
                self.t_1pct = float(t0 + frac * (t - t0))
            else:
                self.t_1pct = float(t)
        self._last = (t, E)

    def _bound_tail_current(self, x_end: NDArray, t_end: float, engine_peak: float) -> None:
        """The continuous loop's exact tail: its currents are not stepped; a bound says whether they can
        pass the peak seen.

        Each motor's current on the unsaturated loop is a row of the state, ``i = G [x; -K x]``, so
        :meth:`~.loop.ClosedLoop.row_bound` (every closed-loop mode decays: the modal sum) bounds it from the
        tail's start on (the default study: at most 1.3 % of the peak seen)."""
        loop = self.loop
        G = np.asarray(loop.current_matrix, float)
        n = loop.Acl.shape[0]
        x = np.asarray(x_end, float)[:n]
        self.bound_tail_current(float(np.max(loop.row_bound(G[:, :n] - G[:, n:] @ loop.K, x), initial=0.0)),
                                t_end, engine_peak)

    def bound_tail_current(self, bound: float, t_end: float, engine_peak: float = 0.0) -> None:
        """An exact tail from ``t_end`` on whose currents are at most ``bound`` (A): below the peak seen, that
        peak is the whole run's; else a note says the peak is the stepped part's only."""
        seen = max(self.peak_I, engine_peak)
        if bound > seen and not self.inner:
            self.notes.append(f"peak_current {seen:.4g} A is the largest up to t = {t_end:.4g} s: the exact tail's "
                              f"currents after it are bounded by {bound:.4g} A only")

    def finish(self, t_end: float, x_end: NDArray, ended_by: str, *, integrator: str, stored: float = 0.0,
               own_tail: dict[str, float] | None | bool = False, **info) -> SimulationResult:
        """The result. ``stored`` (J) is energy held at the end outside the mechanical energy (a
        hardware run's magnetic energy), for the energy audit. ``own_tail``: ``False`` (default)
        adds the continuous loop's exact tail where it cannot saturate again; an integrator that
        knows its own remainder to infinity passes it (a dict of every form's value) or ``None``
        when it could not bound it."""
        loop, p = self.loop, self.loop.plant
        hardware = loop.hardware is not None and loop.hardware.active
        engine_peak = float(info.get("peak_current_A") or 0.0)  # a hardware engine's own, between its steps
        vals = dict(zip(self.names, self.acc))
        if "J_P" not in vals:  # integrated per motor only
            vals["J_P"] = sum(vals[f"P{k}"] for k in range(p.n_motors))
        E_end = float(p.energy(x_end))
        if p.structural_C is not None and "J_S" not in vals:  # every method must tally what the plant dissipates
            raise ValueError(f"method: {integrator} does not tally the structural dissipation J_S of a damped plant")
        audit = energy_audit(self.E0, E_end + stored, vals["J_P"], vals["J_R"], vals.get("J_S"), vals.get("J_stop"),
                             self.work)
        tail_added = one_sided = False
        unlimited = not np.all(np.isfinite(loop.V_max)) and not hardware
        forced = loop.forcing is not None
        if forced:  # the disturbance goes on: no free decay to add
            self.notes.append(f"an external step or noise acts until t = {t_end:.4g} s: indices are over [0, t_end]")
            tail = None
        elif own_tail is not False:
            tail = own_tail
        elif loop.asymptotically_stable and (loop.in_invariant_set(x_end) or unlimited):
            tail = loop.tail(x_end)
        else:
            tail = None
        if tail is not None:
            for k in vals:
                vals[k] += tail.get(k, 0.0)  # J_stop: none, the stops are provably never reached
            for k in range(p.n_motors):
                part = tail[f"P{k}"]
                if part >= 0:
                    self.drawn[k] += part
                else:
                    self.returned[k] += part
            tail_added = True
            # the continuous loop's tail: its own, or the exact engine's a hand-over passes on
            continuous = own_tail is False or info.get("handover_time") is not None
            if continuous and not self.inner:
                self._bound_tail_current(x_end, t_end, engine_peak)
            if self.power_split and E_end > TAIL_SPLIT_SHARE * self.E0 and not self.inner:
                # |p| and max(p, 0) have no closed-form remainder: each motor's net one, a lower bound
                one_sided = True
                self.notes.append(f"J_P_drawn and J_P_abs: the remainder from t = {t_end:.4g} s ({E_end / self.E0:.2%} "
                                  "of E0 left) is each motor's net value counted on its side, a lower bound (J, "
                                  "J_P_net and J_D are exact); a longer run sharpens them")
        elif forced:
            pass
        elif hardware and not loop.hardware.linear_tail:
            hw = loop.hardware
            added = ", ".join(w for w, on in (("inductance", hw.inductance is not None),
                                              ("slew rate", hw.slew_rate is not None)) if on)
            self.notes.append(f"stopped at t = {t_end:.4g} s by {ended_by}: no exact tail with the hardware's added "
                              f"states ({added}): indices are truncated there")
        else:
            why = "could still saturate" if loop.asymptotically_stable else "is not asymptotically stable"
            self.notes.append(f"stopped at t = {t_end:.4g} s by {ended_by} while the loop {why}: indices are truncated there")
        for k, v in vals.items():
            if not np.isfinite(v):
                raise ArithmeticError(f"{integrator}: index {k} is not finite (the run diverged)")
        idx = Indices.from_totals(vals, *((self.drawn, self.returned) if self.power_split else ()))
        states = self._stack(1)
        phys = getattr(p, "physical", p)  # a plant under a compensator: the series of the plant's states
        n_x = phys.n_states
        self.result = SimulationResult(
            integrator=integrator,
            indices=idx,
            E0=self.E0,
            E_end=E_end,
            t_end=float(t_end),
            energy_audit=float(audit),
            ended_by=ended_by,
            tail_added=tail_added,
            abs_power_bounded=one_sided,
            saturation_time=self.sat_time.copy(),
            saturated_time_any=float(self.sat_any),
            # the applied voltage is sat(-K x), within the limit by definition; the exact engine's probe
            # may read a few 1e-5 V over it at a located switch (its switch-location tolerance)
            peak_voltage=np.minimum(self.peak_V, loop.V_max),
            peak_command=self.peak_cmd.copy(),
            peak_current=max(self.peak_I, engine_peak),
            time_to_1pct=self.t_1pct,
            n_switches=self.n_switches,
            switch_times=np.array([t for t, _ in self._switches], dtype=float),
            switch_patterns=np.array([pat for _, pat in self._switches], dtype=np.int8).reshape(len(self._switches),
                                                                                               p.n_motors),
            t=self._stack(0),
            x=states[:, :n_x],
            V=self._stack(2),
            current=self._stack(3),
            energy=np.sum((states @ p.energy_matrix) * states, axis=1),
            stats=RunStats(**info),
            notes=tuple(self.notes),
            labels=ResultLabels.from_plant(phys),
            compensator_x=states[:, n_x:] if states.shape[1] > n_x else None,
            disturbance_work=self.work,
        )
        return self.result
